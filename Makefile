# drillriser_ros developer entry points. ROS 2 Jazzy comes from PyPI wheels
# (ros-jazzy-*) inside .venv, so no /opt/ros setup script is sourced.

SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
VENV_ABS := $(abspath $(VENV))
BIN := $(VENV_ABS)/bin
STAMP := $(VENV)/.drillriser-installed

# ---- ROS 2 environment, exported once for every target -------------------
# DDS stays on loopback, always (not overridable): discovery range LOCALHOST, and the shipped
# Fast DDS profile config/dds/loopback_only.xml (UDP receive locators on 127.0.0.1 only, plus
# shared memory, unicast discovery to 127.0.0.1) for every target (test, demo, bench; CI runs
# `make test` through .ci/run), never a profile of the caller's. See docs/deployment.md.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
DDS_PROFILE := $(CURDIR)/config/dds/loopback_only.xml
ifneq ($(wildcard $(DDS_PROFILE)),)
export FASTRTPS_DEFAULT_PROFILES_FILE := $(DDS_PROFILE)
export FASTDDS_DEFAULT_PROFILES_FILE := $(DDS_PROFILE)
else
unexport FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE
endif
# Domain 42 unless the caller picks another (e.g. `make test ROS_DOMAIN_ID=57`).
ROS_DOMAIN_ID ?= 42
export ROS_DOMAIN_ID
# Only Fast DDS is installed; naming it keeps rmw selection explicit.
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
# ament_index_python looks packages up here (the wheels install into the venv
# prefix: .venv/share/<pkg>/...). rclpy pub/sub itself does not need it.
export AMENT_PREFIX_PATH := $(VENV_ABS)
# rcl writes log files; keep them out of ~/.ros.
export ROS_LOG_DIR ?= $(CURDIR)/out/ros_log
# Nothing may point DDS at other hosts.
unexport ROS_STATIC_PEERS
# LD_LIBRARY_PATH is not set here on purpose: the ros-wheels-bootstrapper .pth
# (installed with ros-jazzy-rclpy) re-executes the venv's python once with the
# wheel library dirs on LD_LIBRARY_PATH.

# What pytest runs, and extra options (e.g. `make test TESTS=test/ros PYTEST_ARGS=-x`).
TESTS ?= test/
PYTEST_ARGS ?=
# What ruff checks (narrow it locally, e.g. `make test RUFF_PATHS=test`).
RUFF_PATHS ?= .

.PHONY: help venv test lint demo bench screenshots clean distclean

# A bare `make` lists the targets (CI calls `make test` explicitly: .ci/run).
help:
	@echo "drillriser_ros: make TARGET (the first run builds $(VENV) with pip install -e '.[all]')"
	@echo "  demo         paper run with a Rerun recording, watch circle, 60 s live twin (out/)"
	@echo "  test         ruff, then pytest (narrow with TESTS=test/cli PYTEST_ARGS=-x)"
	@echo "  lint         ruff check (RUFF_PATHS=...)"
	@echo "  bench        run every benchmarks/*.py"
	@echo "  screenshots  regenerate the README's images (docs/screenshots.py)"
	@echo "  clean        remove out/, build/, install/, log/ and the caches"
	@echo "  distclean    clean, then remove the virtual environment $(VENV)"

venv: $(STAMP)

# Reinstall only when the packaging inputs change.
$(STAMP): setup.py setup.cfg
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip
	$(BIN)/python -m pip install -e '.[all]'
	@# setuptools' editable wheels skip setup.py data_files: link them into the venv
	@# prefix so ament_index_python finds share/drillriser_ros (live, like the source).
	mkdir -p $(VENV)/share/ament_index/resource_index/packages $(VENV)/share/drillriser_ros
	ln -sfn $(CURDIR)/resource/drillriser_ros \
		$(VENV)/share/ament_index/resource_index/packages/drillriser_ros
	ln -sfn $(CURDIR)/package.xml $(VENV)/share/drillriser_ros/package.xml
	ln -sfn $(CURDIR)/config $(VENV)/share/drillriser_ros/config
	touch $@

lint: venv
	$(BIN)/ruff check $(RUFF_PATHS)

test: venv
	$(BIN)/ruff check $(RUFF_PATHS)
	$(BIN)/python -m pytest $(TESTS) $(PYTEST_ARGS)

demo: venv
	$(BIN)/drillriser simulate config/cases/paper_2000m.yaml --out out/paper_2000m \
		--rerun out/paper_2000m/paper_2000m.rrd
	$(BIN)/drillriser watch-circle config/cases/deepwater_2000m_operational.yaml --out out/watch_circle
	@echo "== live twin: drillriser node + drillriser feed for 60 s on loopback (ROS_DOMAIN_ID=$(ROS_DOMAIN_ID))"
	@mkdir -p out/live_twin
	$(BIN)/drillriser node --duration 62 --summary out/live_twin/summary.json \
		--mcap out/live_twin/live_twin.mcap --rerun out/live_twin/live_twin.rrd \
		--ros-args --params-file config/drillriser.yaml & node=$$!; \
	trap 'kill $$node 2>/dev/null' INT TERM; \
	sleep 3; $(BIN)/drillriser feed --duration 60; wait $$node
	$(BIN)/drillriser mcap-info out/live_twin/live_twin.mcap
	@echo "== outputs:"
	@echo "   out/paper_2000m/            offline paper run: tables, summary.json, figures/, paper_2000m.rrd"
	@echo "   out/live_twin/live_twin.mcap every input and output topic of the live run (Foxglove, ros2 bag play, drillriser replay)"
	@echo "   out/live_twin/live_twin.rrd  Rerun recording: $(BIN)/rerun out/live_twin/live_twin.rrd"
	@echo "   out/live_twin/summary.json   final alarm levels and performance; ROS logs in $(ROS_LOG_DIR)"

bench: venv
	@shopt -s nullglob; files=(benchmarks/*.py); \
	if [ $${#files[@]} -eq 0 ]; then echo "no benchmarks/*.py to run"; exit 0; fi; \
	for f in "$${files[@]}"; do \
		echo "== $$f"; $(BIN)/python "$$f" || exit $$?; \
	done

clean:
	rm -rf out build install log .pytest_cache .ruff_cache .mypy_cache *.egg-info
	find . -path ./$(VENV) -prune -o -type d -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)

# The README's images from the operational case: a live node + feed run (domain 66, loopback),
# the Rerun web viewer screenshotted by headless Chromium on 127.0.0.1, the watch circle.
screenshots: venv
	command -v chromium >/dev/null || (apt-get update && apt-get install -y chromium)
	$(BIN)/python docs/screenshots.py
