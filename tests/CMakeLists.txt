include(GoogleTest)
file(GLOB CMG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# Tests of optional libraries (test_sim_*, test_render*, test_ompl*) build only with the library.
if(NOT TARGET cmg_sim)
  list(FILTER CMG_TEST_SOURCES EXCLUDE REGEX "/test_sim_[^/]*$")
endif()
if(NOT TARGET cmg_render)
  list(FILTER CMG_TEST_SOURCES EXCLUDE REGEX "/test_render[^/]*$")
endif()
if(NOT TARGET cmg_ompl)
  list(FILTER CMG_TEST_SOURCES EXCLUDE REGEX "/test_ompl[^/]*$")
endif()
# A subset of the test files, for slow builds such as the sanitizer ones (scripts/sanitize.sh):
# a regex on the file name; test_helpers.cpp is always built. The subset does not build the `cmg`
# executable, so the CLI tests in it need `cmake --build <dir> --target cmg` first.
set(CMG_TEST_ONLY "" CACHE STRING "Build only the test_*.cpp files whose names match this regex")
if(CMG_TEST_ONLY)
  set(kept)
  foreach(file ${CMG_TEST_SOURCES})
    get_filename_component(name ${file} NAME)
    if(name STREQUAL "test_helpers.cpp" OR name MATCHES "${CMG_TEST_ONLY}")
      list(APPEND kept ${file})
    endif()
  endforeach()
  set(CMG_TEST_SOURCES ${kept})
endif()
# The viewer's mesh reduction lives in app/ (no library of its own): compiled in for its test.
add_executable(cmg_tests ${CMG_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/app/view_mesh.cpp)
# FCL: the strict tests' own dense collision loop, independent of
# planner/postprocess/path_certifier.cpp.
find_package(fcl 0.7 REQUIRED)
# cmg_options: the command line's option tables, which the help tests compare --help-all with.
target_link_libraries(cmg_tests PRIVATE cmg_pipeline cmg_options fcl GTest::gtest GTest::gtest_main)
target_include_directories(cmg_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cmg_tests PRIVATE
  CMG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CMG_BINARY_DIR="${PROJECT_BINARY_DIR}"
  CMG_EXE="$<TARGET_FILE:cmg>")
if(NOT CMG_TEST_ONLY)
  add_dependencies(cmg_tests cmg)
endif()
foreach(lib cmg_sim cmg_render cmg_ompl)
  if(TARGET ${lib})
    target_link_libraries(cmg_tests PRIVATE ${lib})
  endif()
endforeach()
# Sanitized code runs 5-10x slower than the Release build (scripts/sanitize.sh).
if(CMG_SANITIZE)
  set(CMG_TEST_TIMEOUT 3600)
else()
  set(CMG_TEST_TIMEOUT 600)
endif()
gtest_discover_tests(cmg_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${CMG_TEST_TIMEOUT})

# The viewer's page in headless Chromium (viewer/test/viewer_test.mjs, docs/viewer.md): skipped
# (exit 77) without chromium or playwright-core, and without node.
find_program(CMG_NODE_EXECUTABLE node)
if(CMG_NODE_EXECUTABLE)
  add_test(NAME viewer_browser
           COMMAND ${CMG_NODE_EXECUTABLE} ${PROJECT_SOURCE_DIR}/viewer/test/viewer_test.mjs
                   $<TARGET_FILE:cmg> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/test-scratch/viewer_browser)
  set_tests_properties(viewer_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
else()
  add_test(NAME viewer_browser COMMAND ${CMAKE_COMMAND} -E echo "SKIP: node is not installed")
  set_tests_properties(viewer_browser PROPERTIES SKIP_REGULAR_EXPRESSION "SKIP:")
endif()

# The Python package (python/, docs/python.md): pytest files under tests/python and the quick
# start example, against the module in the build tree.
if(TARGET cmg_python)
  set(CMG_PYTHON_ENV PYTHONPATH=${PROJECT_BINARY_DIR}/python CMG_EXE=$<TARGET_FILE:cmg>
                     CMG_SOURCE_DIR=${PROJECT_SOURCE_DIR})
  # Sanitizer builds: python3 is not instrumented, so it loads the runtime first (CMakeLists.txt).
  if(CMG_SANITIZER_RUNTIME)
    list(APPEND CMG_PYTHON_ENV LD_PRELOAD=${CMG_SANITIZER_RUNTIME})
  endif()
  add_test(NAME python_pytest
           COMMAND ${CMAKE_COMMAND} -E env ${CMG_PYTHON_ENV} ${Python_EXECUTABLE} -m pytest -q
                   -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  add_test(NAME python_quickstart
           COMMAND ${CMAKE_COMMAND} -E env ${CMG_PYTHON_ENV} ${Python_EXECUTABLE}
                   ${PROJECT_SOURCE_DIR}/examples/quickstart.py
                   ${PROJECT_BINARY_DIR}/test-scratch/python_quickstart)
  set_tests_properties(python_pytest python_quickstart PROPERTIES TIMEOUT 900)
endif()

# The install (docs/install.md): `cmake --install` into a fresh prefix, a consumer project
# (tests/install_consumer) built against it, its start clearance compared with `cmg inspect`'s.
# Not in the sanitizer or subset builds: the consumer would link without the sanitizer runtime.
if(NOT CMG_TEST_ONLY AND NOT CMG_SANITIZE)
  add_test(NAME install_consumer
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DCMG_EXE=$<TARGET_FILE:cmg>
                   -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install_consumer
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/test-scratch/install_consumer
                   -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
                   -DGENERATOR=${CMAKE_GENERATOR} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.cmake)
  set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 300)
endif()

# The Slurm job array under a real one-node Slurm cluster (tests/slurm/slurm_array_test.sh,
# docs/bench.md): minutes and root daemons, so opt-in: skipped unless CMG_SLURM_TEST=1
# (`CMG_SLURM_TEST=1 ctest -L slurm`).
add_test(NAME slurm_array
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_array_test.sh --if-enabled
                 $<TARGET_FILE:cmg>)
set_tests_properties(slurm_array PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 1800)
