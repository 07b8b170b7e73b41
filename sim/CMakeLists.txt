# sim: convex decomposition, MJCF generation, MuJoCo kinematic/dynamic replay, FCL cross-check.
find_package(mujoco 2.2 REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(ccd REQUIRED)
# qhull (reentrant) builds the convex pieces; MuJoCo's own config already requires it installed.
find_library(QHULL_R_LIB qhull_r REQUIRED)
file(GLOB CMG_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_sim STATIC ${CMG_SIM_SOURCES})
target_link_libraries(cmg_sim PUBLIC cmg_postprocess PRIVATE mujoco::mujoco fcl ccd ${QHULL_R_LIB}
                      OpenMP::OpenMP_CXX)
