# A C++ program outside the qdmp tree, built against an installed qdmp with
# find_package: what a user's robot code does. `make test` builds it and the
# Python tests run it on models saved from Python.
cmake_minimum_required(VERSION 3.18)
project(qdmp_consumer LANGUAGES CXX)

find_package(qdmp 0.2 REQUIRED COMPONENTS core)
add_executable(qdmp_consumer main.cpp)
target_link_libraries(qdmp_consumer PRIVATE qdmp::core)
target_compile_options(qdmp_consumer PRIVATE -Wall -Wextra)
