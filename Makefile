# Two commands on a fresh machine: `make run` and `make test`. Both set up .venv first.
# Development: `make lint` (ruff, mypy on src/), `make test-fast` (no ROS graph, no long
# mission), `make docs` (the Sphinx site, warnings are errors) - .pre-commit-config.yaml runs them.
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.setup-done
# ROS packages in dependency order: contract, nodes, bring-up (which starts the nodes).
ROS_PKGS := uav_mpc_ros sim_pkg enemy_pkg planner_pkg uav_mpc_bringup

.PHONY: setup run test test-fast lint docs bench bench-fleet campaign figures clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml msgs/package.xml msgs/CMakeLists.txt \
          $(wildcard msgs/msg/*.msg msgs/action/*.action) $(foreach p,$(ROS_PKGS),$(p)/setup.py)
	test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -r requirements.txt
	$(PIP) install -q --no-build-isolation ./msgs
	$(PIP) install -q -e ".[test,docs]"
	$(PIP) install -q $(addprefix ./,$(ROS_PKGS))
	touch $(STAMP)

run: setup
	$(VENV)/bin/uav-mpc launch scenarios/thesis-7.1.yaml --mode minmax --record runs/thesis-7.1-minmax

test: setup
	$(VENV)/bin/python -m pytest -q

# The tests that need no ROS graph and no long mission (markers in pyproject.toml).
test-fast: setup
	$(VENV)/bin/python -m pytest -q -m "not ros and not slow"

lint: setup
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy

# The documentation site: its tutorials run while it builds; any warning fails the build.
docs: setup
	$(VENV)/bin/python -m sphinx -E -W --keep-going -q -b html docs build/docs/html
	@echo "docs: build/docs/html/index.html"

bench: setup
	$(VENV)/bin/uav-mpc bench --json runs/bench.json --plot runs/bench.png

# Ten UAVs through the ROS 2 stack in lockstep (docs/fleet.md): the fleet's real-time factor and
# each process's CPU per step, fleet-10 cut to 60 s of mission (a minute or two of both cores).
bench-fleet: setup
	$(PY) tools/fleet_cpu.py scenarios/fleet-10.yaml --max-time 60 --out runs/fleet-cpu

figures: setup
	$(VENV)/bin/uav-mpc figures --out runs/figures

clean:
	rm -rf $(VENV) runs build msgs/build
