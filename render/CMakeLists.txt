# render: off-screen pictures of motions (OSMesa + MuJoCo's renderer, PNG via libpng).
find_package(mujoco 2.2 REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
file(GLOB CMG_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_render STATIC ${CMG_RENDER_SOURCES})
target_link_libraries(cmg_render PUBLIC cmg_geometry
                      PRIVATE mujoco::mujoco PkgConfig::OSMESA PNG::PNG Threads::Threads
                              OpenMP::OpenMP_CXX)
