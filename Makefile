# stvtol workspace. Every target bootstraps the environment itself (`make setup` is idempotent).
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.stvtol-setup
PACKAGES := $(sort $(dir $(wildcard src/*/setup.py)))
# DDS never leaves this machine.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: setup test demo bench lint clean

setup: $(STAMP)

$(STAMP): requirements.txt $(wildcard src/*/setup.py) $(wildcard src/*/setup.cfg) $(wildcard src/*/package.xml)
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python 3.11 is required)"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-build-isolation --no-deps $(addprefix -e ,$(PACKAGES))
	$(BIN)/python -c "import rclpy, numpy, scipy, numba, rosbags, mcap_ros2; print('environment ready')"
	$(BIN)/python -m stvtol_common.compiled
	@touch $(STAMP)

test: setup
	$(BIN)/python -m pytest

demo: setup
	$(BIN)/stvtol-demo

bench: setup
	$(BIN)/python benchmarks/run_all.py

lint: setup
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) build install log .pytest_cache
