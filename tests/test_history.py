"""Comments and docstrings of the packages say what the code does and why, not when.

No date and no issue number in any comment or docstring of the core (src/), the contract
(uav_mpc_ros), the nodes or the bring-up: measured history belongs to the changelog
(docs/changelog.md) and the generated performance pages. Read with tokenize and ast, so string
literals that are data (a message, a key) are not judged, only comments and docstrings.
"""

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("src", "uav_mpc_ros", "sim_pkg", "enemy_pkg", "planner_pkg", "uav_mpc_bringup")
MONTHS = ("January|February|March|April|June|July|August|September|October|November|December"
          "|Jan|Feb|Mar|Apr|Jun|Jul|Aug|Sep|Sept|Oct|Nov|Dec")
#: What history looks like: an issue or pull-request number, a calendar date in any of the
#: usual spellings, a month with a year, "yesterday"/"last week".
HISTORY = re.compile(
    r"\b(issues?|PR|pull request|ticket)\s*#?\d+"
    r"|(?<![\w&])#\d+\b"
    rf"|\b\d{{1,2}}(st|nd|rd|th)?\s+({MONTHS}|May)\b"
    rf"|\b({MONTHS}|May)\s+\d{{1,2}}(st|nd|rd|th)?\b"
    rf"|\b({MONTHS})\b(\s+(of\s+)?20\d\d)?"
    r"|\b20\d\d-[01]\d-[0-3]\d\b"
    r"|\b(yesterday|last week|this session|earlier session)\b",
    re.IGNORECASE,
)
#: Month abbreviations that are ordinary words in lower case ("mar", "dec" for decrement...).
CASE_SENSITIVE_MONTHS = re.compile(rf"^({MONTHS})$")


def files() -> list[Path]:
    found = []
    for package in PACKAGES:
        found += [p for p in (REPO / package).rglob("*.py")
                  if "build" not in p.relative_to(REPO).parts]
    return sorted(found)


def docstrings(source: str) -> list[tuple[int, str]]:
    """(line, text) of every module, class and function docstring, and attribute docstrings."""
    found = []
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            for stmt in body:
                if (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)
                        and isinstance(stmt.value.value, str)):
                    found.append((stmt.lineno, stmt.value.value))
    return found


def comments(source: str) -> list[tuple[int, str]]:
    return [(tok.start[0], tok.string) for tok in
            tokenize.generate_tokens(io.StringIO(source).readline)
            if tok.type == tokenize.COMMENT]


def history(text: str) -> list[str]:
    hits = []
    for match in HISTORY.finditer(text):
        word = match.group(0)
        # a bare month name is judged case-sensitively: "Dec" is a month, "dec" is not
        if re.fullmatch(r"[A-Za-z]+", word) and not CASE_SENSITIVE_MONTHS.match(word):
            continue
        hits.append(word)
    return hits


def test_the_pattern_finds_history_and_leaves_code_words_alone():
    assert history("the 2-core machine of 23 December")
    assert history("Issue 10 asks for 5 %")
    assert history("(issues 4, 10)")
    assert history("see #12")
    assert history("measured on 2026-12-23")
    assert history("in December 2026")
    assert not history("dt = 0.2 s, N = 20, 3 ms with 10 discs (Jardine 2015, eq. 5.12)")
    assert not history("dec the counter; a mar on the plot; may be empty")


@pytest.mark.parametrize("path", files(), ids=lambda p: str(p.relative_to(REPO)))
def test_no_date_or_issue_number_in_a_comment_or_docstring(path):
    source = path.read_text()
    found = [f"{path.relative_to(REPO)}:{line}: {hit!r}"
             for line, text in comments(source) + docstrings(source) for hit in history(text)]
    assert not found, "history in comments/docstrings (move it to docs/changelog.md):\n" + \
        "\n".join(found)
