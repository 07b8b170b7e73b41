# geometry: the chart and its metric, the SDF grids (build, cache files), the clearance oracle on
# them, a problem's prepared grids and samples, and exact point depth on the meshes.
file(GLOB CMG_GEOMETRY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_geometry STATIC ${CMG_GEOMETRY_SOURCES})
target_link_libraries(cmg_geometry PUBLIC cmg_models OpenMP::OpenMP_CXX)
