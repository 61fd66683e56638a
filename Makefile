# make demo | make test: each sets up what it needs (venv, colcon build) first.
SHELL := /bin/bash
VENV := .venv
DEPS_STAMP := $(VENV)/.requirements.sha256
BUILD_STAMP := ros2_ws/install/.whip-build-stamp
SOURCES := $(shell find ros2_ws/src -type f -not -path '*/__pycache__/*' -not -name '*.pyc')
RUN := . scripts/env.sh &&

.PHONY: setup build test demo bench atlas docker docker-demo clean

setup: $(BUILD_STAMP)

$(DEPS_STAMP): requirements.txt scripts/setup_venv.sh
	bash scripts/setup_venv.sh

$(BUILD_STAMP): $(DEPS_STAMP) $(SOURCES) scripts/build_workspace.sh
	bash scripts/build_workspace.sh
	touch $@

build: $(BUILD_STAMP)

# Two workers, a module each at a time (tests/conftest.py gives each its own ROS domain),
# in the order tests/conftest.py sets (the longest first: xdist's default would run the
# files with the most tests first, and the one-test demo last, beside an idle worker);
# then the tests that time themselves or load the machine (marked alone), with nothing
# beside them.
TESTS := tests ros2_ws/src/*/test
test: setup
	$(RUN) status=0; \
	python -m pytest -n 2 --dist loadfile --no-loadscope-reorder -m 'not alone' $(TESTS) || status=$$?; \
	python -m pytest -m alone $(TESTS) || status=$$?; \
	exit $$status

demo: setup
	$(RUN) whip demo --target 3

bench: setup
	$(RUN) whip bench episode

# The atlas `whip strike` plans from, shipped in whip_strike/atlas/ (README: its time).
atlas: setup
	$(RUN) whip atlas build --out ros2_ws/src/whip_strike/atlas/strike-atlas.npz \
	    --movements 4096 --workers 2 --resume

# The image whip:latest (docker/Dockerfile; its Debian base made here if none can be pulled).
docker:
	bash scripts/docker-build.sh whip:latest

# The demo's search through the three containers of docker/compose.yaml; its bag in runs/.
docker-demo: docker
	bash scripts/docker-demo.sh

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log
