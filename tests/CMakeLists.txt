include(GoogleTest)
file(GLOB CMG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(cmg_tests ${CMG_TEST_SOURCES})
target_link_libraries(cmg_tests PRIVATE cmg_planner GTest::gtest GTest::gtest_main)
target_compile_definitions(cmg_tests PRIVATE
  CMG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CMG_BINARY_DIR="${PROJECT_BINARY_DIR}"
  CMG_EXE="$<TARGET_FILE:cmg>")
add_dependencies(cmg_tests cmg)
foreach(lib cmg_sim cmg_render)
  if(TARGET ${lib})
    target_link_libraries(cmg_tests PRIVATE ${lib})
  endif()
endforeach()
gtest_discover_tests(cmg_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
