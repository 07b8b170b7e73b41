# search: the planners over the clearance oracle (sampler, contact-aware extender, tree, nearest
# neighbour, goal test, CMG-RRT / TR-RRT / RRT), and the OMPL baselines as cmg_ompl below.
file(GLOB CMG_SEARCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# cmg_search builds without OMPL.
list(REMOVE_ITEM CMG_SEARCH_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ompl_baselines.cpp)
add_library(cmg_search STATIC ${CMG_SEARCH_SOURCES})
# libccd: GJK for the disassembled goal test (disassembly_test.cpp).
find_package(ccd REQUIRED)
target_link_libraries(cmg_search PUBLIC cmg_geometry PRIVATE ccd)

option(CMG_BUILD_OMPL "Build the OMPL baseline planners (cmg_ompl)" ON)
if(CMG_BUILD_OMPL)
  # Not pkg-config: ompl.pc injects -std=c++14. No imported target: include dirs + libraries.
  find_package(ompl 1.5 REQUIRED)
  add_library(cmg_ompl STATIC ${CMAKE_CURRENT_SOURCE_DIR}/ompl_baselines.cpp)
  # SYSTEM keeps OMPL's and Boost's header warnings out of -Wall -Wextra; ompl_baselines.h
  # itself includes no OMPL header.
  target_include_directories(cmg_ompl SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(cmg_ompl PUBLIC cmg_search PRIVATE ${OMPL_LIBRARIES})
endif()
