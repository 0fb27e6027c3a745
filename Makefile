# Two commands on a fresh machine: `make run` and `make test`. Both set up .venv first.
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.setup-done
# ROS packages in dependency order: contract, nodes, bring-up (which starts the nodes).
ROS_PKGS := uav_mpc_ros sim_pkg enemy_pkg planner_pkg uav_mpc_bringup

.PHONY: setup run test bench campaign figures clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml msgs/package.xml msgs/CMakeLists.txt \
          $(wildcard msgs/msg/*.msg msgs/action/*.action) $(foreach p,$(ROS_PKGS),$(p)/setup.py)
	test -x $(PY) || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q -r requirements.txt
	$(PIP) install -q --no-build-isolation ./msgs
	$(PIP) install -q -e .
	$(PIP) install -q $(addprefix ./,$(ROS_PKGS))
	touch $(STAMP)

run: setup
	$(VENV)/bin/uav-mpc launch scenarios/thesis-7.1.yaml --mode minmax --record runs/thesis-7.1-minmax

test: setup
	$(VENV)/bin/python -m pytest -q

bench: setup
	$(VENV)/bin/uav-mpc bench --json runs/bench.json --plot runs/bench.png

figures: setup
	$(VENV)/bin/uav-mpc figures --out runs/figures

clean:
	rm -rf $(VENV) runs build msgs/build
