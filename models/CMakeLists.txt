# models: mesh I/O, validation, repair, normalization, surface sampling, built-in puzzles, problem loading.
file(GLOB CMG_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM CMG_MODELS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mesh_repair.cpp)
# CGAL (header-only; gmp/mpfr for the exact kernel) is confined to the repair translation unit, so
# its slow compile and its -frounding-math touch nothing else.
find_package(CGAL 5.5 REQUIRED)
add_library(cmg_mesh_repair OBJECT mesh_repair.cpp)
target_include_directories(cmg_mesh_repair PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(cmg_mesh_repair PRIVATE CGAL::CGAL Eigen3::Eigen)
# GCC 12 reports a false -Wmaybe-uninitialized inside CGAL's face-intersection test on the lazy
# exact kernel (self_intersections.h, Strict_intersect_faces): silenced for this file only.
target_compile_options(cmg_mesh_repair PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
                       # CGAL's assertions and preconditions stay on in every build type: on the
                       # degenerate surfaces that fuzzing found, corefinement without them
                       # dereferenced invalid handles (a crash in Release); with them it throws,
                       # and repair_mesh turns that into a failed union or an InputError.
                       # Its warnings (printed, not thrown) stay off.
                       -UNDEBUG -DCGAL_NO_WARNINGS)
add_library(cmg_models STATIC ${CMG_MODELS_SOURCES} $<TARGET_OBJECTS:cmg_mesh_repair>)
# Headers include each other as "models/...", "planner/...": the source root, or include/cmg when
# installed.
target_include_directories(cmg_models PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/cmg>)
# The headers are C++20: so are the callers'.
target_compile_features(cmg_models PUBLIC cxx_std_20)
target_link_libraries(cmg_models PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE assimp::assimp OpenMP::OpenMP_CXX gmp mpfr)
