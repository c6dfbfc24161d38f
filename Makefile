# blade_strike_ros — every target creates or updates the venv first, so a fresh machine
# needs only `make run` or `make test`.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
BUILD := build
DOMAIN_ID ?= $(shell echo $$(( ($$$$ % 150) + 50 )))

# The ROS 2 wheels need these; tests use a private domain and loopback discovery.
ROS_ENV = AMENT_PREFIX_PATH=$(abspath $(VENV)) \
          ROS_LOG_DIR=$(abspath $(BUILD))/ros_log \
          ROS_DOMAIN_ID=$(DOMAIN_ID) \
          ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
          MPLBACKEND=Agg \
          PYTHONPATH=$(CURDIR) \
          PATH=$(abspath $(BIN)):$$PATH

.PHONY: venv run test lint bench validate skill bags clean

venv: $(STAMP)

# Three steps, each redone only when its inputs change: the bare venv with pinned build
# tools, the pinned requirements, and the package itself. The package is installed
# non-editable (so data_files land in .venv/share for ament_index lookups) and reinstalled
# whenever a source file changes; tests import the source tree through PYTHONPATH.
# (Do not run two make targets at once while a reinstall is due: pip would race itself.)
BUILD_TOOLS := pip==26.3 setuptools==79.0.1 wheel==0.48.0
BASE_STAMP := $(VENV)/.base
REQ_STAMP := $(VENV)/.requirements
PACKAGE_FILES := $(shell find blade_strike_ros config bags resource -type f -not -name '*.pyc' 2>/dev/null)

$(BASE_STAMP):
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet $(BUILD_TOOLS)
	touch $@

$(REQ_STAMP): requirements.txt $(BASE_STAMP)
	$(BIN)/python -m pip install --quiet -r requirements.txt
	touch $@

$(STAMP): $(REQ_STAMP) setup.py setup.cfg package.xml $(PACKAGE_FILES)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation .
	mkdir -p $(BUILD)/ros_log
	# fill the numba cache for both copies of the kernels (the source tree that make's targets
	# import through PYTHONPATH, and the installed one the venv's blade-strike script imports),
	# so the first run after set-up loads them instead of compiling (about 200 s a copy on this 2-core machine: simulate 50 s, the lock-step run_members 150 s)
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.model.warmup
	cd $(BUILD) && $(abspath $(BIN))/python -m blade_strike_ros.model.warmup
	touch $(STAMP)

run: $(STAMP)
	$(ROS_ENV) $(BIN)/python -m tools.run_demo

# The suite includes the lint checks (test/test_lint.py); `make lint` runs just them.
test: $(STAMP)
	$(ROS_ENV) $(BIN)/python -m pytest -q -p no:cacheprovider test

lint: $(STAMP)
	$(BIN)/python -m ruff check blade_strike_ros tools test
	$(BIN)/python -m mypy

bench: $(STAMP)
	mkdir -p $(BUILD)
	$(ROS_ENV) $(BIN)/python -m tools.bench --readme README.md --json-out $(BUILD)/bench.json

validate: $(STAMP)
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.report --out docs/validation.md
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.calibration --config config/h46_paper.yaml \
		--out docs/data/calibration.json --rotor-base config/h46.yaml --rotor-out config/h46_calibrated.yaml
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.calibration --config config/h46_cw.yaml \
		--cache docs/data/cw/calibration_cases.jsonl --out docs/data/cw/calibration.json \
		--rotor-out config/h46_cw_calibrated.yaml
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.studies_report --config config/h46_paper.yaml --out docs/studies.md
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.rotation_sense --config config/h46.yaml \
		--out config/envelopes/baseline.csv
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.envelope_consistency --out docs/consistency.md
	$(MAKE) skill

# Advisor skill score (issue 11): 216 synthetic engagements/disengagements in turbulent wind,
# cached per case in docs/data/skill_cases.jsonl (a rerun resumes); ~15-30 min on 2 cores.
skill: $(STAMP)
	$(ROS_ENV) $(BIN)/python -m blade_strike_ros.validation.skill --out docs/skill.md

bags: $(STAMP)
	$(ROS_ENV) $(BIN)/blade-strike make-bags --out-dir bags

clean:
	rm -rf $(BUILD) $(VENV)
