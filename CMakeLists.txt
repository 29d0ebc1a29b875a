cmake_minimum_required(VERSION 3.18)
project(qdmp VERSION 0.1.0 LANGUAGES CXX)

# One build for everything: the header library, the Python module (when built
# by scikit-build-core), the gtest suites and the benchmarks. Nothing is
# downloaded: Eigen, KDL, gtest and Google Benchmark come from Debian's packages,
# pybind11 from the Python environment.
if(DEFINED SKBUILD)
  set(qdmp_python_default ON)
else()
  set(qdmp_python_default OFF)
endif()
option(QDMP_BUILD_PYTHON "Build the pybind11 module qdmp._core" ${qdmp_python_default})
option(QDMP_BUILD_TESTS "Build the gtest suites" OFF)
option(QDMP_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(QDMP_SANITIZE "Sanitizer build: leave out the tests that replace malloc, replay the fuzz regressions" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_library(qdmp_core INTERFACE)
add_library(qdmp::core ALIAS qdmp_core)
target_include_directories(qdmp_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(qdmp_core INTERFACE Eigen3::Eigen)
target_compile_features(qdmp_core INTERFACE cxx_std_17)

# qdmp::robot: KDL kinematics, URDF loading (urdfdom) and the control loop.
# Debian's orocos_kdl CMake config exports no imported target, so both
# libraries are found by name.
find_library(QDMP_KDL_LIBRARY orocos-kdl REQUIRED)
find_path(QDMP_KDL_INCLUDE_DIR kdl/chain.hpp REQUIRED)
find_library(QDMP_URDFDOM_LIBRARY urdfdom_model REQUIRED)
find_path(QDMP_URDFDOM_INCLUDE_DIR urdf_parser/urdf_parser.h REQUIRED)
add_library(qdmp_robot STATIC
  cpp/src/robot/kinematics.cpp
  cpp/src/robot/urdf.cpp
  cpp/src/robot/rt_loop.cpp)
add_library(qdmp::robot ALIAS qdmp_robot)
set_target_properties(qdmp_robot PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(qdmp_robot PUBLIC ${QDMP_KDL_INCLUDE_DIR} ${QDMP_URDFDOM_INCLUDE_DIR})
target_link_libraries(qdmp_robot PUBLIC qdmp::core ${QDMP_KDL_LIBRARY} ${QDMP_URDFDOM_LIBRARY})

add_executable(qdmp-rt cpp/apps/qdmp_rt.cpp)
target_link_libraries(qdmp-rt PRIVATE qdmp::robot)

if(QDMP_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core
    python/src/module.cpp
    python/src/bind_quat.cpp
    python/src/bind_dmp.cpp
    python/src/bind_sim.cpp
    python/src/bind_robot.cpp)
  target_link_libraries(_core PRIVATE qdmp::core qdmp::robot)
  install(TARGETS _core DESTINATION qdmp)
  install(TARGETS qdmp-rt DESTINATION ${SKBUILD_SCRIPTS_DIR})
endif()

if(QDMP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(qdmp_tests
    tests/cpp/test_quaternion.cpp
    tests/cpp/test_basis.cpp
    tests/cpp/test_dmp.cpp
    tests/cpp/test_modulation.cpp
    tests/cpp/test_robot.cpp
    tests/cpp/test_robustness.cpp)
  target_link_libraries(qdmp_tests PRIVATE qdmp::core qdmp::robot GTest::gtest GTest::gtest_main)
  target_compile_definitions(qdmp_tests PRIVATE QDMP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(qdmp_tests DISCOVERY_TIMEOUT 60)
  if(NOT QDMP_SANITIZE)
    # Its own binary: it replaces malloc to count every heap allocation.
    add_executable(qdmp_allocation_tests tests/cpp/test_allocation.cpp)
    target_link_libraries(qdmp_allocation_tests PRIVATE qdmp::core qdmp::robot GTest::gtest GTest::gtest_main)
    gtest_discover_tests(qdmp_allocation_tests DISCOVERY_TIMEOUT 60)
  else()
    # The fuzz target's regression inputs, replayed through a plain driver.
    add_executable(qdmp_fuzz_replay tests/fuzz/fuzz_dmp.cpp tests/fuzz/replay_main.cpp)
    target_link_libraries(qdmp_fuzz_replay PRIVATE qdmp::core)
    add_test(NAME fuzz_regressions COMMAND qdmp_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/regressions)
  endif()
  # The README's C++ quick start, built and run so that it stays true.
  add_executable(qdmp_quickstart cpp/apps/quickstart.cpp)
  target_link_libraries(qdmp_quickstart PRIVATE qdmp::core)
  add_test(NAME readme_quickstart COMMAND qdmp_quickstart)
  add_test(NAME qdmp_rt_help COMMAND qdmp-rt --help)
  add_test(NAME qdmp_rt_free_run COMMAND qdmp-rt --duration 0.2 --free-run)
endif()

if(QDMP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(qdmp_bench bench/bench_core.cpp)
  target_link_libraries(qdmp_bench PRIVATE qdmp::robot benchmark::benchmark)
endif()
