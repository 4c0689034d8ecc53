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
	@echo "  demo         paper run with a Rerun recording, watch circle, 90 s live twin on the rig path (out/)"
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
	@# compile the engine's kernels into the cache once, not in a first run's first steps
	$(BIN)/python -c 'from drillriser_ros import KERNEL_CACHE; from drillriser_ros.engine.twin import fill_kernel_cache as fill; from drillriser_ros.io.case_file import load_case; print(f"engine kernels in {KERNEL_CACHE}: ready in {fill(load_case(None)):.1f} s")'
	touch $@

lint: venv
	$(BIN)/ruff check $(RUFF_PATHS)

test: venv
	$(BIN)/ruff check $(RUFF_PATHS)
	$(BIN)/python -m pytest $(TESTS) $(PYTEST_ARGS)

# The live phase runs the rig's data path: the feed writes NMEA 0183 (GNSS position, heading)
# over UDP and serves WITS 0 (drilling values) over TCP, the bridges turn them into vessel/fix,
# vessel/imu and drilling/*, and the node takes its offset from the fix. The vessel drifts
# north-east (60 deg) at 1.1 m/s, a drift-off from 15 m off the well: it crosses the yellow
# circle (about 30 m there) in the first quarter of the run and ends some 10-25 m inside the
# red one (about 130 m there at that drift speed), a few seconds from it.
demo: DEMO_CASE := config/cases/deepwater_2000m_operational.yaml
demo: DEMO_WELL := --set well.latitude=27.195 --set well.longitude=-90.027
demo: DEMO_NMEA_UDP ?= 127.0.0.1:10110
demo: DEMO_WITS_TCP ?= 127.0.0.1:14000
demo: DEMO_SECONDS := 90
demo: DEMO_DRIFT := --set vessel.offset_x=7.5 --set vessel.offset_y=13.0 --drift-direction 60 \
	--drift-speed 1.1
# the flex-joint angles the feed publishes come from this hidden surface current [m/s, deg
# towards, counter-clockwise from east], not the case's: the node fits it (docs/assimilation.md)
demo: DEMO_TRUE_CURRENT := 0.9,45
demo: venv
	$(BIN)/drillriser simulate config/cases/paper_2000m.yaml --out out/paper_2000m \
		--rerun out/paper_2000m/paper_2000m.rrd
	$(BIN)/drillriser watch-circle $(DEMO_CASE) --out out/watch_circle
	@echo "== live twin for $(DEMO_SECONDS) s on loopback (ROS_DOMAIN_ID=$(ROS_DOMAIN_ID)): drillriser feed -> NMEA over UDP $(DEMO_NMEA_UDP) -> nmea-bridge, WITS over TCP $(DEMO_WITS_TCP) -> wits-bridge -> drillriser node ($(DEMO_CASE), position from vessel/fix)"
	@mkdir -p out/live_twin
	$(BIN)/drillriser node --case $(DEMO_CASE) $(DEMO_WELL) --duration $(DEMO_SECONDS) \
		--summary out/live_twin/summary.json --mcap out/live_twin/live_twin.mcap \
		--rerun out/live_twin/live_twin.rrd \
		--ros-args --params-file config/drillriser.yaml -p inputs.position_source:=fix & node=$$!; \
	trap 'kill $$node $$nmea $$wits $$feed 2>/dev/null' EXIT INT TERM; \
	$(BIN)/drillriser nmea-bridge --udp $(DEMO_NMEA_UDP) & nmea=$$!; \
	$(BIN)/drillriser wits-bridge --tcp $(DEMO_WITS_TCP) & wits=$$!; \
	$(BIN)/drillriser feed --case $(DEMO_CASE) $(DEMO_WELL) $(DEMO_DRIFT) \
		--wait-for-twin --nmea-udp $(DEMO_NMEA_UDP) --nmea-rate 2 \
		--wits-serve $(DEMO_WITS_TCP) --true-current $(DEMO_TRUE_CURRENT) & feed=$$!; \
	wait $$node; status=$$?; \
	kill -TERM $$feed $$wits $$nmea 2>/dev/null; wait $$feed $$wits $$nmea; \
	trap - EXIT INT TERM; exit $$status
	$(BIN)/drillriser mcap-info out/live_twin/live_twin.mcap
	@echo "== outputs:"
	@echo "   out/paper_2000m/            offline paper run: tables, summary.json, figures/, paper_2000m.rrd"
	@echo "   out/watch_circle/           the operational case's watch circle: watch_circle.csv, summary.json, figures/"
	@echo "   out/live_twin/live_twin.mcap every input and output topic of the live run (Foxglove, ros2 bag play, drillriser replay)"
	@echo "   out/live_twin/live_twin.rrd  Rerun recording: $(BIN)/rerun out/live_twin/live_twin.rrd"
	@echo "   out/live_twin/summary.json   final alarm levels and performance; ROS logs in $(ROS_LOG_DIR)"
	@echo "== what reached the node through the bridges (its last /diagnostics in out/live_twin/live_twin.mcap):"
	@$(BIN)/python -m drillriser_ros.replay.statuses out/live_twin/live_twin.mcap \
		--true-current $(DEMO_TRUE_CURRENT)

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
