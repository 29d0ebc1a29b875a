# The C++ examples, built against an installed qdmp, as your program would be:
#   cmake -S examples/cpp -B build/examples -DCMAKE_BUILD_TYPE=Release \
#         -DCMAKE_PREFIX_PATH="$(python -m qdmp --cmake-dir)"
cmake_minimum_required(VERSION 3.18)
project(qdmp_examples LANGUAGES CXX)

find_package(qdmp 0.4 REQUIRED COMPONENTS core)

add_executable(quickstart quickstart.cpp)  # the README's C++ quick start
target_link_libraries(quickstart PRIVATE qdmp::core)

add_executable(rollout_model rollout_model.cpp)  # qdmp-rollout: any saved model, CSV out
target_link_libraries(rollout_model PRIVATE qdmp::core)

add_executable(rhythmic_wipe rhythmic_wipe.cpp)  # a rhythmic Cartesian DMP: fit, a change, a stop
target_link_libraries(rhythmic_wipe PRIVATE qdmp::core)
