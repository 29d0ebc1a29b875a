# C++ programs outside the qdmp tree, built against the qdmp of the venv's
# wheel with find_package (CMAKE_PREFIX_PATH=$(python -m qdmp --cmake-dir)),
# as a user builds theirs: the examples (examples/cpp) and a program that
# fits and saves a model in C++ for the Python tests.
cmake_minimum_required(VERSION 3.18)
project(qdmp_consumer LANGUAGES CXX)

find_package(qdmp 0.4 REQUIRED COMPONENTS core)
add_executable(qdmp_consumer main.cpp)
target_link_libraries(qdmp_consumer PRIVATE qdmp::core)
target_compile_options(qdmp_consumer PRIVATE -Wall -Wextra)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../examples/cpp examples)
