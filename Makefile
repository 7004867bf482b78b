# ommp_ros1: make setup | demo | test | lint | bench | clean
SHELL := /bin/bash
PY := .venv/bin/python
SCENARIO ?= warehouse
ROBOTS ?= 8
RVIZ ?= 0

.PHONY: setup ws demo test unit rostest test-e2e lint bench clean screenshot

setup:
	@bash scripts/setup.sh

# Rebuild only the catkin workspace (after adding a message or node).
ws: setup

demo: setup
	@bash scripts/demo.sh "$(SCENARIO)" "$(ROBOTS)" "$(RVIZ)"

# rviz under Xvfb -> docs/rviz.png, of the running fleet or of BAG=run.bag.
screenshot: setup
	@bash scripts/screenshot.sh $(if $(BAG),--bag "$(BAG)") --out "$(or $(OUT),docs/rviz.png)"

test: setup lint unit rostest

unit:
	@$(PY) -m pytest -q

rostest:
	@bash scripts/rostests.sh

# The end-to-end fleet rostest alone (make test runs it with the others).
test-e2e: setup
	@bash scripts/rostests.sh test/rostest/fleet_e2e.test

lint:
	@echo "[lint] Python 3.8 compatibility (vermin) of the package and nodes"
	@.venv/bin/vermin -q --no-tips --violations -t=3.8- src/ommp_ros1 nodes \
	  || { echo "[lint] code needs a Python newer than 3.8 (Noetic's)"; exit 1; }
	@py38=$$(ls -d $$HOME/.pyenv/versions/3.8*/bin/python3.8 2>/dev/null | head -1); \
	if [ -n "$$py38" ]; then echo "[lint] byte-compiling with $$py38"; \
	  $$py38 -m compileall -q src/ommp_ros1 >/dev/null || { echo "[lint] Python 3.8 cannot compile the package"; exit 1; }; fi
	@echo "[lint] catkin_lint"
	@catkin_lint -q --strict -W1 . || { echo "[lint] catkin_lint found problems"; exit 1; }
	@echo "[lint] the core imports no ROS"
	@! grep -rlE "^\s*(import|from)\s+(rospy|tf2_ros|[a-z_]+_msgs)\b" src/ommp_ros1 --include=*.py \
	  | grep -v "/ros/" || { echo "[lint] ROS imports outside src/ommp_ros1/ros"; exit 1; }

bench: setup
	@$(PY) -m ommp_ros1 bench all --out bench/results

clean:
	rm -rf .catkin_ws .stamps out
