# lviq developer entry points. `make demo` and `make test` set everything up themselves.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
BUILD_DIR := build/py
JOBS ?= $(shell nproc)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
export CMAKE_BUILD_PARALLEL_LEVEL := $(JOBS)

# Debian packages the core builds against, and the Mesa libraries MuJoCo renders with offscreen.
APT_PACKAGES := build-essential pkg-config libeigen3-dev libceres-dev libopencv-dev \
  libopencv-contrib-dev libpcl-dev libgtest-dev libgmock-dev libtbb-dev libtinyxml2-dev \
  libosmesa6 libgl1 libegl1 libegl-mesa0 libgl1-mesa-dri
EXTRAS := all
# The gtests and the C++ examples are built with the module; ctest runs both.
CMAKE_TEST_DEFINES := -Ccmake.define.LVIQ_BUILD_TESTS=ON -Ccmake.define.LVIQ_BUILD_EXAMPLES=ON
PIP_BUILD_FLAGS := --no-build-isolation -Cbuild-dir=$(BUILD_DIR) $(CMAKE_TEST_DEFINES)

.PHONY: deps apt venv build test ci-install test-cpp test-py sdist-check demo bench clean

deps: apt $(VENV)/.deps-stamp

apt:
	@missing=$$(for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:" $$missing; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(VENV)/.deps-stamp: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "scikit-build-core>=0.10" "pybind11>=2.12" "cmake>=3.20" ninja build
	$(PIP) install $(PIP_BUILD_FLAGS) -e ".[$(EXTRAS)]"
	touch $@

# Rebuild the core and the module after a C++ change (incremental, in $(BUILD_DIR)).
build: deps
	$(PIP) install -q --no-deps $(PIP_BUILD_FLAGS) -e .

# On a developer's machine the tests run against the editable build. In CI (CI=true) they run
# against the package as a user gets it: the sdist, installed into a fresh venv with build
# isolation, its gtests built in that same compile. A source tarball that does not build is a
# known failure of peers' packages, and this way it costs no second compile.
ifeq ($(CI),true)
test: ci-install
else
test: build
endif
	$(MAKE) test-cpp test-py

ci-install: apt
	rm -rf $(VENV) $(BUILD_DIR) dist
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip build
	$(PY) -m build --sdist -o dist .
	$(PIP) install --no-cache-dir "lviq[$(EXTRAS)] @ file://$$(ls $(CURDIR)/dist/lviq-*.tar.gz)" \
	  -Cbuild-dir=$(CURDIR)/$(BUILD_DIR) $(CMAKE_TEST_DEFINES)
	cd /tmp && $(CURDIR)/$(VENV)/bin/lviq --version

test-cpp:
	LVIQ_SHARED_DIR=$(abspath $(CURDIR)/../shared) ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

# The notebooks run as tests too (nbmake), so what they show stays true.
test-py:
	$(PY) -m pytest -q tests $(wildcard notebooks/*.ipynb) --nbmake

# The sdist into a separate fresh venv, without touching .venv (what CI does, by hand).
sdist-check: deps
	rm -rf dist build/sdist-venv
	$(PY) -m build --sdist --no-isolation -o dist .
	$(PYTHON) -m venv build/sdist-venv
	build/sdist-venv/bin/pip install -q dist/lviq-*.tar.gz -Ccmake.define.LVIQ_BUILD_EXAMPLES=ON
	cd /tmp && $(CURDIR)/build/sdist-venv/bin/lviq --version

# The demo recording and run land in $(DEMO_DIR) (results/ is not in git).
DEMO_DIR ?= results/demo
demo: build
	$(VENV)/bin/lviq --version
	$(PY) examples/imu_initialisation.py
	$(VENV)/bin/lviq simulate smoke -o $(DEMO_DIR)/smoke
	$(VENV)/bin/lviq run $(DEMO_DIR)/smoke/recording.mcap --mode full --rerun -o $(DEMO_DIR)/run
	@echo "open the run with: rerun $(DEMO_DIR)/run/run.rrd; figure: $(DEMO_DIR)/run/trajectory.png"


bench: build
	$(PY) -m lviq.bench.voxel_map
	$(PY) -m lviq.bench.vision
	$(PY) -m lviq.bench.viko
	$(PY) -m lviq.bench.livox_decode
	$(VENV)/bin/lviq bench --scenarios smoke  # full run: --scenarios campus_trot,corridor_trot,night_pronk
	# Issue figures on the long recordings (simulated into the cache first when missing: slow).
	$(PY) -m lviq.bench.liko       # campus_trot timing/KISS-ICP/RSS, corridor_trot degeneracy -> results/liko
	$(PY) -m lviq.bench.legs_slip  # campus_slip legs drift and foot residuals -> results/legs_slip
	$(PY) -m lviq.bench.threads --recording $(HOME)/.cache/lviq/sim/campus_trot --mode full --max-seconds 60  # where the wall time goes

clean:
	rm -rf build dist $(VENV)
