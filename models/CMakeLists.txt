# models: mesh I/O, validation, normalization, surface sampling, built-in puzzles, problem loading.
file(GLOB CMG_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_models STATIC ${CMG_MODELS_SOURCES})
target_include_directories(cmg_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(cmg_models PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE assimp::assimp OpenMP::OpenMP_CXX)
