# The same checks as `make lint` and `make test-fast`, with the project's own .venv (run
# `make setup` first): `.venv/bin/pre-commit install --hook-type pre-commit --hook-type pre-push`.
# Lint runs at every commit; the fast tests before a push.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (make lint)
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy on src/ (make lint)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^src/.*\.py$
      - id: test-fast
        name: make test-fast
        entry: make test-fast
        language: system
        pass_filenames: false
        always_run: true
        stages: [pre-push]
