file(GLOB CMG_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cmg ${CMG_APP_SOURCES})
target_link_libraries(cmg PRIVATE cmg_planner CLI11::CLI11)
# The README promises the executable at build/cmg.
set_target_properties(cmg PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
