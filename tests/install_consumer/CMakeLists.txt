# A C++ project outside the source tree that uses an installed cmg (docs/install.md):
#   cmake -S tests/install_consumer -B consumer -DCMAKE_PREFIX_PATH=<prefix> && cmake --build consumer
cmake_minimum_required(VERSION 3.22)
project(cmg_consumer LANGUAGES CXX)
find_package(cmg 0.1 REQUIRED)
add_executable(start_clearance main.cpp)
target_link_libraries(start_clearance PRIVATE cmg::planner)
# Where the package's built-in scenes are, for the default argument.
target_compile_definitions(start_clearance PRIVATE CMG_SCENES_DIR="${cmg_SCENES_DIR}")
