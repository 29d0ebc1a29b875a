# qdmp: `make demo`, `make test`, `make bench`. Each installs what is missing
# first: Debian packages with apt-get (as root), Python packages with pip into
# the project venv .venv/. Nothing is downloaded at build or test time.

SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
CMAKE := $(VENV)/bin/cmake
CPP_BUILD := build/cpp
JOBS ?= 2
APT_PACKAGES := g++ make git python3 python3-venv python3-dev libeigen3-dev liborocos-kdl-dev liburdfdom-dev \
  libgtest-dev
BUILD_TOOLS := "scikit-build-core>=0.10" "pybind11>=2.12" cmake ninja

.PHONY: demo test test-cpp test-python bench system-deps venv install clean

demo: install
	$(VENV)/bin/qdmp reproduce --out results

test: test-cpp test-python

test-cpp: system-deps venv
	$(CMAKE) -S . -B $(CPP_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DQDMP_BUILD_TESTS=ON \
	  -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV))/bin/ninja
	$(CMAKE) --build $(CPP_BUILD) -j$(JOBS)
	$(VENV)/bin/ctest --test-dir $(CPP_BUILD) --output-on-failure -j$(JOBS)

test-python: install
	$(PY) -m pytest -q tests/python

# Debian packages, installed only when one is missing.
system-deps:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(VENV)/.tools: pyproject.toml
	@[ -x $(PY) ] || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q $(BUILD_TOOLS) numpy
	touch $@

venv: system-deps $(VENV)/.tools

# Builds and installs the package with its test and plot extras; the CMake
# build directory under build/ is kept, so a rebuild is incremental.
install: venv
	$(PIP) install -q --no-build-isolation ".[test,plot,lasa]"

bench: install
	$(PIP) install -q ".[bench]" --no-build-isolation
	$(CMAKE) -S . -B $(CPP_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DQDMP_BUILD_BENCH=ON \
	  -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV))/bin/ninja
	$(CMAKE) --build $(CPP_BUILD) -j$(JOBS)
	$(CPP_BUILD)/qdmp_bench
	$(PY) bench/compare.py

clean:
	rm -rf build results
