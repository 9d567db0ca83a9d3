# RATS — the two commands are `make demo` and `make test` (see README.md).
#
#   make setup   Debian packages + .venv (idempotent; seconds when ready)
#   make build   catkin_make with the venv's interpreter
#   make test    setup + build + every test; last line "N passed, N failed, N skipped"
#   make demo    setup + build + the lab headless and the tidy-up scenario
#   make bench   setup (with bench extras) + build + bench/*.py -> bench/RESULTS.md (BENCH_ARGS="--quick --only ik", "--only ik --update";
#                the system test runs RATS_BENCH_JOBS labs side by side, default cores // 2)
#   make clean   remove build/, devel/, test_results/
#
# Variables: JOBS (parallel build jobs, default: cores), TESTS (a pattern: run only matching
# suites, e.g. `make test TESTS=rats_ik`), VENV.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV ?= $(ROOT)/.venv
PY := $(VENV)/bin/python
JOBS ?= $(shell nproc)
BUILD_TYPE ?= RelWithDebInfo
# One build at a time in this tree, even when several shells run make build/test.
LOCK := flock $(ROOT)/build/.build.lock
# Everything runs with the venv first on PATH and the workspace sourced; ROS talks over loopback
# only unless the user says otherwise (SPEC §10, security).
export ROS_IP ?= 127.0.0.1
export ROS_HOSTNAME ?= 127.0.0.1
export PYTHONDONTWRITEBYTECODE := 1
ENV := export PATH="$(VENV)/bin:$$PATH"; set +u; source $(ROOT)/devel/setup.bash; set -u;

.PHONY: setup build test demo bench clean

setup:
	@bash $(ROOT)/setup/install.sh

build: setup
	@mkdir -p $(ROOT)/build
	@cd $(ROOT) && export PATH="$(VENV)/bin:$$PATH" && $(LOCK) catkin_make --source $(ROOT) \
	    -DPYTHON_EXECUTABLE=$(PY) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DCATKIN_ENABLE_TESTING=ON \
	    -j$(JOBS) 2>&1 | $(PY) $(ROOT)/tools/quiet_build.py

test: build
	@$(ENV) $(PY) $(ROOT)/tools/run_tests.py --root $(ROOT) $(if $(TESTS),--only '$(TESTS)')

demo: build
	@$(ENV) $(PY) $(ROOT)/tools/demo.py

bench: build
	@bash $(ROOT)/setup/install.sh --bench
	@$(ENV) $(PY) $(ROOT)/tools/run_bench.py --root $(ROOT) $(BENCH_ARGS)

clean:
	rm -rf $(ROOT)/build $(ROOT)/devel $(ROOT)/test_results
