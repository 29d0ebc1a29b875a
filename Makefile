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
APT_PACKAGES := g++ make git python3 python3-venv python3-dev libeigen3-dev nlohmann-json3-dev liborocos-kdl-dev \
  liburdfdom-dev libgtest-dev libbenchmark-dev doxygen
BUILD_TOOLS := "scikit-build-core>=0.10" "pybind11>=2.12" cmake ninja

# GCC collects its garbage from 2 GiB of heap on rather than from 128 MiB:
# every compile here takes about a tenth less time, the largest 3.4 GB of
# memory instead of 2.6; the code compiled is the same. (CMake takes CXXFLAGS
# when it first configures a build folder, the wheel's included.)
GCC_GC_FLAGS := --param=ggc-min-expand=400 --param=ggc-min-heapsize=2097152
ifneq ($(shell $${CXX:-c++} --version 2>/dev/null | grep -c "Free Software Foundation"),0)
ifeq ($(findstring ggc-min-heapsize,$(CXXFLAGS)),)
export CXXFLAGS += $(GCC_GC_FLAGS)
endif
endif

.PHONY: demo test docs test-cpp test-consumer consumer-build test-core-only test-python pytest-run stubs test-sanitize fuzz bench system-deps venv \
  install clean

demo: install
	$(VENV)/bin/qdmp reproduce --out results

# After the gtest suites, the consumer programs (once the package is
# installed), the configuration without the robot part and the package build
# side by side.
test: test-cpp
	@$(MAKE) --no-print-directory -j3 consumer-build test-core-only install
	@$(MAKE) --no-print-directory pytest-run

CMAKE_CONFIGURE = $(CMAKE) -G Ninja -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV))/bin/ninja

# The gtest suites at -O1: the same code and IEEE arithmetic as at -O3 (no
# fast-math), compiled a fifth faster; the Python tests run the -O3 wheel, and
# `make bench` rebuilds at -O3. Only the test programs are built here: the
# programs the wheel installs (qdmp-rt, qdmp-rollout) are tested as installed.
CPP_TEST_TARGETS := qdmp_tests
test-cpp: system-deps venv
	$(CMAKE_CONFIGURE) -S . -B $(CPP_BUILD) -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
	  -DQDMP_BUILD_TESTS=ON -DQDMP_BUILD_ROLLOUT=OFF
	$(CMAKE) --build $(CPP_BUILD) -j$(JOBS) --target $(CPP_TEST_TARGETS)
	$(VENV)/bin/ctest --test-dir $(CPP_BUILD) --output-on-failure -j$(JOBS)

# C++ programs outside the tree (tests/consumer and examples/cpp) built as a
# user builds theirs: against the C++ package of the venv's wheel, found with
# find_package(qdmp) on CMAKE_PREFIX_PATH=$(python -m qdmp --cmake-dir); the
# Python tests run them on models saved from Python. At -O1, as the gtest
# suites: the same IEEE arithmetic as -O3 (their rollouts equal the -O3
# wheel's to the bit), compiled faster. The example rollout_model is left out:
# its source is the wheel's qdmp-rollout, which the tests run.
CONSUMER_TARGETS := qdmp_consumer quickstart rhythmic_wipe
test-consumer: test-cpp
	@$(MAKE) --no-print-directory consumer-build

consumer-build: install
	$(CMAKE_CONFIGURE) -S tests/consumer -B build/consumer -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_PREFIX_PATH=$$($(PY) -m qdmp --cmake-dir)
	$(CMAKE) --build build/consumer -j$(JOBS) --target $(CONSUMER_TARGETS)

# The C++ API reference, from the header comments (Doxygen, from Debian), in
# build/docs/cpp/html; any Doxygen warning fails it.
docs: system-deps
	mkdir -p build/docs/cpp && doxygen docs/cpp/Doxyfile

# qdmp without its robot part (no KDL, no urdfdom), configured: the Python
# tests check that the build asks for no KDL and has the module qdmp._core
# but not qdmp._robot, and run the wheel's package without _robot. Not
# compiled: that _core is the wheel's, the same sources with the same
# definitions (the robot part is a module of its own).
test-core-only: system-deps venv
	$(CMAKE_CONFIGURE) -S . -B build/core-only -DQDMP_BUILD_ROBOT=OFF -DQDMP_BUILD_PYTHON=ON \
	  -Dpybind11_DIR=$$($(PY) -m pybind11 --cmakedir)

test-python: install
	@$(MAKE) --no-print-directory pytest-run

pytest-run:
	QDMP_CONSUMER=$(abspath build/consumer/qdmp_consumer) QDMP_CORE_ONLY=$(abspath build/core-only) \
	  $(PY) -m pytest -q -n $(JOBS) tests/python

# The typed stubs of the private module qdmp._core, generated from the built
# module (a test fails when the committed stubs no longer match it).
stubs: install
	$(PY) tests/python/stubs.py --write

# The gtest suites and the fuzz regressions under AddressSanitizer and
# UndefinedBehaviorSanitizer (the allocation tests, which replace malloc, are
# left out of this build).
SANITIZE_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
test-sanitize: system-deps venv
	$(CMAKE) -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DQDMP_BUILD_TESTS=ON \
	  -DQDMP_SANITIZE=ON -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS)" -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV))/bin/ninja
	$(CMAKE) --build build/sanitize -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  $(VENV)/bin/ctest --test-dir build/sanitize --output-on-failure -j$(JOBS)

# libFuzzer (clang) on the DMPs, their online inputs and the model loader, with
# ASan and UBSan, for FUZZ_SECONDS (inputs up to 4 KiB); the
# corpus is kept in build/fuzz-corpus, crashes land in tests/fuzz/regressions/.
FUZZ_SECONDS ?= 60
fuzz: system-deps venv
	@$(MAKE) --no-print-directory system-deps APT_PACKAGES="clang libclang-rt-14-dev"
	mkdir -p build/fuzz-corpus tests/fuzz/regressions
	$(CMAKE) -S . -B build/fuzz-config -DQDMP_BUILD_ROBOT=OFF -DQDMP_BUILD_ROLLOUT=OFF > /dev/null  # qdmp/version.hpp
	clang++ -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
	  -I cpp/include -I cpp/paper -I build/fuzz-config/include -I /usr/include/eigen3 tests/fuzz/fuzz_dmp.cpp \
	  -o build/fuzz_dmp
	build/fuzz_dmp -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -len_control=0 -artifact_prefix=tests/fuzz/regressions/ \
	  -print_final_stats=1 build/fuzz-corpus tests/fuzz/regressions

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

# C++ benchmarks (Google Benchmark from Debian), then qdmp against its peers
# The C++ repetitions are interleaved at random across the benchmarks, so that
# each median spans the whole run: this shared machine's speed changes within
# seconds, and back-to-back repetitions put a benchmark's median wholly in a
# fast or a slow spell.
# in Python: speed (bench/compare.py) and accuracy at equal kernel count
# (bench/accuracy.py). OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE, where the machine sets
# them, slow a current numpy: they are unset for the peer comparison only.
bench: install
	$(PIP) install -q wheel setuptools cython  # the peers build from sdists in this environment
	$(PIP) install -q --no-build-isolation ".[bench]"
	$(CMAKE) -S . -B $(CPP_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O3 -DNDEBUG" -DQDMP_BUILD_BENCH=ON \
	  -DCMAKE_MAKE_PROGRAM=$(abspath $(VENV))/bin/ninja
	$(CMAKE) --build $(CPP_BUILD) -j$(JOBS) --target qdmp_bench qdmp_step_instructions qdmp_step_instructions_cartesian \
	  qdmp_step_instructions_rhythmic
	$(CPP_BUILD)/qdmp_bench --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true \
	  --benchmark_display_aggregates_only=true --benchmark_min_time=0.1 \
	  --benchmark_out=build/bench_cpp.json --benchmark_out_format=json > /dev/null
	$(PY) bench/summarize_cpp.py build/bench_cpp.json | tee bench/latest_cpp.txt
	@command -v valgrind > /dev/null || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq valgrind)
	$(PY) bench/count_instructions.py $(CPP_BUILD)/qdmp_step_instructions $(CPP_BUILD)/qdmp_step_instructions_cartesian \
	  $(CPP_BUILD)/qdmp_step_instructions_rhythmic \
	  | tee -a bench/latest_cpp.txt
	env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(PY) bench/compare.py
	env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(PY) bench/accuracy.py

clean:
	rm -rf build results
