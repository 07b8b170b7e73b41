# postprocess: what happens to a found path before it is written: shortcut and densify, exact
# repair, and the strict FCL certificate on the raw meshes.
file(GLOB CMG_POSTPROCESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_postprocess STATIC ${CMG_POSTPROCESS_SOURCES})
# FCL: the certificate (path_certifier.cpp). Not pkg-config: fcl.pc injects -std=c++11.
find_package(fcl 0.7 REQUIRED)
target_link_libraries(cmg_postprocess PUBLIC cmg_search PRIVATE fcl)
