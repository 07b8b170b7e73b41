# cmg_bench: the benchmark harness behind `cmg bench` (spec, run list, process runner, reports).
file(GLOB CMG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_bench STATIC ${CMG_BENCH_SOURCES})
target_link_libraries(cmg_bench PUBLIC cmg_models nlohmann_json::nlohmann_json)
