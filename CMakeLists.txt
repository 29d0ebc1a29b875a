cmake_minimum_required(VERSION 3.18)
# The version of qdmp is written here and only here: pyproject.toml reads it
# (scikit-build-core's regex provider), the C++ headers get it through the
# generated qdmp/version.hpp and Python through qdmp._core.__version__.
project(qdmp VERSION 0.4.1 LANGUAGES CXX)

# One build for everything: the header library, the robot library and its
# program, the Python module (when built by scikit-build-core), the gtest
# suites and the benchmarks. Nothing is downloaded: Eigen, nlohmann-json, KDL,
# urdfdom, gtest and Google Benchmark come from Debian's packages, pybind11
# from the Python environment.
if(DEFINED SKBUILD)
  set(qdmp_python_default ON)
else()
  set(qdmp_python_default OFF)
endif()
option(QDMP_BUILD_PYTHON "Build the pybind11 module qdmp._core" ${qdmp_python_default})
option(QDMP_BUILD_ROBOT "Build qdmp::robot (KDL, urdfdom) and qdmp-rt" ON)
option(QDMP_BUILD_TESTS "Build the gtest suites" OFF)
option(QDMP_BUILD_ROLLOUT "Build and install qdmp-rollout, the example program that rolls out any model" ON)
option(QDMP_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(QDMP_SANITIZE "Sanitizer build: leave out the allocation tests, which replace malloc" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
include(GNUInstallDirs)

# Warnings on for qdmp's own code, not for its users.
function(qdmp_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)

configure_file(cpp/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/qdmp/version.hpp @ONLY)

# qdmp::core: the header library (Eigen and nlohmann-json only).
add_library(qdmp_core INTERFACE)
add_library(qdmp::core ALIAS qdmp_core)
set_target_properties(qdmp_core PROPERTIES EXPORT_NAME core)
target_include_directories(qdmp_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>)
target_link_libraries(qdmp_core INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_features(qdmp_core INTERFACE cxx_std_17)
set(qdmp_export_targets qdmp_core)

# qdmp_paper: the paper's application in C++ (cpp/paper/qdmp/paper: the
# embedded demo generator, the simulated robot under disturbance, the
# experiment's setting), beside the library: compiled into the Python module,
# qdmp-rt, the tests and benchmarks, never installed.
add_library(qdmp_paper INTERFACE)
target_include_directories(qdmp_paper INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/paper)
target_link_libraries(qdmp_paper INTERFACE qdmp_core)

# qdmp-rollout: the installed example program (examples/cpp/rollout_model.cpp):
# rolls out any saved model, CSV out. (make test's gtest build leaves it out:
# the tests run the wheel's.) Defined first: Ninja starts the targets in the
# order they are defined, and the wheel's build ends soonest when this long
# compile starts at once, not after the module's.
set(qdmp_programs)
if(QDMP_BUILD_ROLLOUT)
  add_executable(qdmp-rollout examples/cpp/rollout_model.cpp)
  target_link_libraries(qdmp-rollout PRIVATE qdmp::core)
  qdmp_warnings(qdmp-rollout)
  list(APPEND qdmp_programs qdmp-rollout)
endif()

# qdmp::robot: KDL kinematics, URDF loading (urdfdom) and the control loop.
# Debian's orocos_kdl CMake config exports no imported target, so both
# libraries are found by name.
if(QDMP_BUILD_ROBOT)
  find_library(QDMP_KDL_LIBRARY orocos-kdl REQUIRED)
  find_path(QDMP_KDL_INCLUDE_DIR kdl/chain.hpp REQUIRED)
  find_library(QDMP_URDFDOM_LIBRARY urdfdom_model REQUIRED)
  find_path(QDMP_URDFDOM_INCLUDE_DIR urdf_parser/urdf_parser.h REQUIRED)
  add_library(qdmp_robot STATIC
    cpp/src/robot/kinematics.cpp
    cpp/src/robot/urdf.cpp
    cpp/src/robot/rt_loop.cpp)
  add_library(qdmp::robot ALIAS qdmp_robot)
  set_target_properties(qdmp_robot PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME robot)
  target_include_directories(qdmp_robot PUBLIC ${QDMP_KDL_INCLUDE_DIR} ${QDMP_URDFDOM_INCLUDE_DIR})
  target_link_libraries(qdmp_robot PUBLIC qdmp::core ${QDMP_KDL_LIBRARY} ${QDMP_URDFDOM_LIBRARY})
  qdmp_warnings(qdmp_robot)

  add_executable(qdmp-rt cpp/apps/qdmp_rt.cpp)
  target_link_libraries(qdmp-rt PRIVATE qdmp::robot qdmp_paper)
  qdmp_warnings(qdmp-rt)
  list(APPEND qdmp_export_targets qdmp_robot)
endif()

if(QDMP_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  # qdmp._core: the DMPs, the quaternions and the simulation; qdmp._robot
  # (the robot part, beside it where it is built) takes _core's DMPs (one
  # pybind11, one registry of types). Without it qdmp still imports, and
  # qdmp.robot says what is missing.
  pybind11_add_module(_core python/src/module.cpp python/src/bind_quat.cpp python/src/bind_sim.cpp
    python/src/bind_dmp.cpp)
  target_link_libraries(_core PRIVATE qdmp::core qdmp_paper)
  qdmp_warnings(_core)
  set(qdmp_python_modules _core)
  if(QDMP_BUILD_ROBOT)
    pybind11_add_module(_robot python/src/bind_robot.cpp)
    target_link_libraries(_robot PRIVATE qdmp::robot qdmp_paper)
    qdmp_warnings(_robot)
    list(APPEND qdmp_python_modules _robot)
  endif()
endif()

# The C++ package: headers, the robot library, the programs and the CMake
# config for find_package(qdmp) -> qdmp::core, qdmp::robot. In the wheel it
# sits in the Python package's folder (python -m qdmp --cmake-dir prints it),
# the programs on the environment's PATH; otherwise under the install prefix.
if(DEFINED SKBUILD)
  install(TARGETS ${qdmp_python_modules} DESTINATION qdmp)
  set(qdmp_include_dir qdmp/include)
  set(qdmp_lib_dir qdmp/lib)
  set(qdmp_bin_dir ${SKBUILD_SCRIPTS_DIR})
else()
  set(qdmp_include_dir ${CMAKE_INSTALL_INCLUDEDIR})
  set(qdmp_lib_dir ${CMAKE_INSTALL_LIBDIR})
  set(qdmp_bin_dir ${CMAKE_INSTALL_BINDIR})
endif()
target_include_directories(qdmp_core INTERFACE $<INSTALL_INTERFACE:${qdmp_include_dir}>)
install(DIRECTORY cpp/include/qdmp DESTINATION ${qdmp_include_dir})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/qdmp/version.hpp DESTINATION ${qdmp_include_dir}/qdmp)
install(TARGETS ${qdmp_export_targets} EXPORT qdmpTargets
  ARCHIVE DESTINATION ${qdmp_lib_dir} LIBRARY DESTINATION ${qdmp_lib_dir})
if(QDMP_BUILD_ROBOT)
  list(APPEND qdmp_programs qdmp-rt)
endif()
if(qdmp_programs)
  install(TARGETS ${qdmp_programs} RUNTIME DESTINATION ${qdmp_bin_dir})
endif()
set(qdmp_cmake_dir ${qdmp_lib_dir}/cmake/qdmp)
install(EXPORT qdmpTargets NAMESPACE qdmp:: DESTINATION ${qdmp_cmake_dir})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/qdmpConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/qdmpConfig.cmake
  INSTALL_DESTINATION ${qdmp_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/qdmpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/qdmpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/qdmpConfigVersion.cmake
  DESTINATION ${qdmp_cmake_dir})

if(QDMP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # The fuzz target (tests/fuzz) is compiled into the suites, which replay its
  # regression inputs (test_fuzz_regressions.cpp): the harness keeps compiling.
  set(qdmp_test_sources
    tests/fuzz/fuzz_dmp.cpp
    tests/cpp/test_fuzz_regressions.cpp
    tests/cpp/test_quaternion.cpp
    tests/cpp/test_basis.cpp
    tests/cpp/test_forcing_table.cpp
    tests/cpp/test_dmp.cpp
    tests/cpp/test_cartesian.cpp
    tests/cpp/test_model_json.cpp
    tests/cpp/test_modulation.cpp
    tests/cpp/test_robustness.cpp
    tests/cpp/test_ownership.cpp
    tests/cpp/test_integrator.cpp
    tests/cpp/test_step_paths.cpp
    tests/cpp/test_turns.cpp
    tests/cpp/test_demos.cpp
    tests/cpp/test_rhythmic.cpp
    tests/cpp/test_shaping.cpp)
  if(QDMP_BUILD_ROBOT)
    list(APPEND qdmp_test_sources tests/cpp/test_robot.cpp)
  endif()
  if(NOT QDMP_SANITIZE)
    # It replaces malloc to count every heap allocation of the binary; the
    # sanitizers replace malloc themselves.
    list(PREPEND qdmp_test_sources tests/cpp/test_allocation.cpp)
  endif()
  add_executable(qdmp_tests ${qdmp_test_sources})
  # Every suite instantiates the same DMP templates; compiled in two batches
  # (one a core) they are instantiated and optimised twice, not twelve times.
  list(LENGTH qdmp_test_sources qdmp_test_count)
  math(EXPR qdmp_test_batch "(${qdmp_test_count} + 1) / 2")
  set_target_properties(qdmp_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${qdmp_test_batch})
  target_link_libraries(qdmp_tests PRIVATE qdmp::core qdmp_paper GTest::gtest GTest::gtest_main)
  if(QDMP_BUILD_ROBOT)
    target_link_libraries(qdmp_tests PRIVATE qdmp::robot)
  endif()
  target_compile_definitions(qdmp_tests PRIVATE QDMP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data"
                             QDMP_FUZZ_REGRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/regressions")
  if(QDMP_BUILD_ROBOT)
    target_compile_definitions(qdmp_tests PRIVATE QDMP_WITH_ROBOT=1)
  endif()
  qdmp_warnings(qdmp_tests)
  gtest_discover_tests(qdmp_tests DISCOVERY_TIMEOUT 60)
endif()

if(QDMP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(qdmp_bench bench/bench_core.cpp)
  target_link_libraries(qdmp_bench PRIVATE qdmp::robot qdmp_paper benchmark::benchmark)
  add_executable(qdmp_step_instructions bench/step_instructions.cpp)
  target_link_libraries(qdmp_step_instructions PRIVATE qdmp::core qdmp_paper)
  add_executable(qdmp_step_instructions_cartesian bench/step_instructions_cartesian.cpp)
  target_link_libraries(qdmp_step_instructions_cartesian PRIVATE qdmp::core qdmp_paper)
  add_executable(qdmp_step_instructions_rhythmic bench/step_instructions_rhythmic.cpp)
  target_link_libraries(qdmp_step_instructions_rhythmic PRIVATE qdmp::core)
endif()
