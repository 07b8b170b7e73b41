# planner: SDF grid, clearance oracle, configuration chart, (later) samplers and planners.
file(GLOB CMG_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The OMPL baselines are the separate library cmg_ompl below: cmg_planner builds without OMPL.
list(REMOVE_ITEM CMG_PLANNER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ompl_baselines.cpp)
# The plan pipeline (plan_*.cpp) is the separate library cmg_pipeline below: it runs the OMPL
# baselines too when they are built.
set(CMG_PIPELINE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/plan_options.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/plan_pipeline.cpp ${CMAKE_CURRENT_SOURCE_DIR}/plan_postprocess.cpp)
list(REMOVE_ITEM CMG_PLANNER_SOURCES ${CMG_PIPELINE_SOURCES})
add_library(cmg_planner STATIC ${CMG_PLANNER_SOURCES})
# libccd: GJK for the disassembled goal test (planner/disassembly_test.cpp).
find_package(ccd REQUIRED)
# FCL: the strict certificate of a path on the raw meshes (planner/path_certifier.cpp). Not
# pkg-config: fcl.pc injects -std=c++11.
find_package(fcl 0.7 REQUIRED)
target_link_libraries(cmg_planner PUBLIC cmg_models OpenMP::OpenMP_CXX PRIVATE ccd fcl)

option(CMG_BUILD_OMPL "Build the OMPL baseline planners (cmg_ompl)" ON)
if(CMG_BUILD_OMPL)
  # Not pkg-config: ompl.pc injects -std=c++14. No imported target: include dirs + libraries.
  find_package(ompl 1.5 REQUIRED)
  add_library(cmg_ompl STATIC ${CMAKE_CURRENT_SOURCE_DIR}/ompl_baselines.cpp)
  # SYSTEM keeps OMPL's and Boost's header warnings out of -Wall -Wextra; ompl_baselines.h
  # itself includes no OMPL header.
  target_include_directories(cmg_ompl SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(cmg_ompl PUBLIC cmg_planner PRIVATE ${OMPL_LIBRARIES})
endif()

# The plan pipeline (planner/plan_pipeline.h): what `cmg plan`, the Python package and C++
# callers run after loading a problem.
add_library(cmg_pipeline STATIC ${CMG_PIPELINE_SOURCES})
target_link_libraries(cmg_pipeline PUBLIC cmg_planner)
if(TARGET cmg_ompl)
  target_link_libraries(cmg_pipeline PUBLIC cmg_ompl)
  target_compile_definitions(cmg_pipeline PRIVATE CMG_HAVE_OMPL)
endif()

# cmg::planner: what a C++ caller links to load a problem, query the clearance oracle and plan
# (geometry, search and pipeline; the installed package's umbrella target, docs/install.md).
add_library(cmg_planner_umbrella INTERFACE)
target_link_libraries(cmg_planner_umbrella INTERFACE cmg_pipeline cmg_planner cmg_models)
set_target_properties(cmg_planner_umbrella PROPERTIES EXPORT_NAME planner)
add_library(cmg::planner ALIAS cmg_planner_umbrella)
