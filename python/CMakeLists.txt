# The Python package `cmg` (docs/python.md): one pybind11 extension module for Debian's python3,
# beside its type stub cmg.pyi, in <build>/python (PYTHONPATH=build/python) and installed into
# that Python's site-packages.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for")
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

file(GLOB CMG_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no LTO (the static libraries are not LTO objects) and no stripping.
pybind11_add_module(cmg_python MODULE NO_EXTRAS ${CMG_PYTHON_SOURCES})
set_target_properties(cmg_python PROPERTIES OUTPUT_NAME cmg
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(cmg_python PRIVATE cmg_options cmg_pipeline)
foreach(lib cmg_sim cmg_render)
  if(TARGET ${lib})
    string(TOUPPER ${lib} LIB_UPPER)
    target_link_libraries(cmg_python PRIVATE ${lib})
    target_compile_definitions(cmg_python PRIVATE ${LIB_UPPER}=1)
  endif()
endforeach()

# The stub, written by the module itself from the option table (cmg._stub()). In a sanitizer
# build python3 needs the runtime preloaded (CMakeLists.txt); its own allocations at exit are not
# leaks to report here.
set(CMG_PYTHON_BUILD_ENV PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR})
if(CMG_SANITIZER_RUNTIME)
  list(APPEND CMG_PYTHON_BUILD_ENV LD_PRELOAD=${CMG_SANITIZER_RUNTIME} ASAN_OPTIONS=detect_leaks=0)
endif()
add_custom_command(TARGET cmg_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E env ${CMG_PYTHON_BUILD_ENV}
          ${Python_EXECUTABLE} -c "import cmg, sys; open(sys.argv[1], 'w').write(cmg._stub())"
          ${CMAKE_CURRENT_BINARY_DIR}/cmg.pyi
  COMMENT "Writing python/cmg.pyi from the option table" VERBATIM)

# site-packages of that Python, relative to the install prefix (site_packages.py), so that
# --prefix moves it too.
execute_process(
  COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/site_packages.py ${CMAKE_INSTALL_PREFIX}
  OUTPUT_VARIABLE CMG_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(CMG_PYTHON_INSTALL_DIR ${CMG_PYTHON_SITE} CACHE PATH
    "Where cmake --install puts the package (relative: under the install prefix)")
install(TARGETS cmg_python LIBRARY DESTINATION ${CMG_PYTHON_INSTALL_DIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cmg.pyi DESTINATION ${CMG_PYTHON_INSTALL_DIR})
