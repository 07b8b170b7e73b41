# planner: SDF grid, clearance oracle, configuration chart, (later) samplers and planners.
file(GLOB CMG_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_planner STATIC ${CMG_PLANNER_SOURCES})
target_link_libraries(cmg_planner PUBLIC cmg_models OpenMP::OpenMP_CXX)
