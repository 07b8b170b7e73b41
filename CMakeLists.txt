cmake_minimum_required(VERSION 3.22)
project(cmg VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -march is left to the user (CMG_NATIVE) so binaries stay portable across the machine kind.
option(CMG_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)
option(CMG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CMG_BUILD_BENCH "Build the benchmark programs" ON)

add_compile_options(-Wall -Wextra)
if(CMG_NATIVE)
  add_compile_options(-march=native)
endif()
# Sanitizer builds (docs/reliability.md): a comma list such as "address,undefined" or "thread",
# added to every target's compile and link lines. UBSan does not recover, so a finding fails the
# test that hit it instead of scrolling past.
set(CMG_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
if(CMG_SANITIZE)
  if(CMG_SANITIZE MATCHES "thread" AND CMG_SANITIZE MATCHES "address")
    message(FATAL_ERROR "CMG_SANITIZE: thread cannot be combined with address")
  endif()
  # Debug information comes from the build type's flags (scripts/sanitize.sh: line tables only).
  add_compile_options(-fsanitize=${CMG_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${CMG_SANITIZE})
  if(CMG_SANITIZE MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=all)
    add_link_options(-fno-sanitize-recover=all)
  endif()
  # The Python module is loaded by an uninstrumented python3, so the sanitizer runtime has to be
  # preloaded there (CMG_SANITIZER_RUNTIME, used by python/ and the Python tests); `cmg` run from
  # Python inherits the preload, and a preloaded shared runtime aborts an executable that carries
  # clang's default static copy. Every target therefore links the shared runtime, as GCC does by
  # default. Not for TSan: clang 14's shared TSan runtime crashes before main (SIGSEGV, any
  # program, checked on the 2-core cpp machine), so the thread build has no Python package.
  if(CMG_SANITIZE MATCHES "thread")
    if(CMG_BUILD_PYTHON)
      message(STATUS "CMG_SANITIZE=thread: the Python package is not built (no shared TSan runtime)")
    endif()
    set(CMG_BUILD_PYTHON OFF CACHE BOOL "Build the Python package (pybind11, NumPy)" FORCE)
  else()
    if(CMG_SANITIZE MATCHES "address")
      set(runtime asan)
    elseif(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      set(runtime ubsan_standalone)
    else()
      set(runtime ubsan)
    endif()
    if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      set(runtime_file libclang_rt.${runtime}-${CMAKE_SYSTEM_PROCESSOR}.so)
    else()
      set(runtime_file lib${runtime}.so)
    endif()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime_file}
                    OUTPUT_VARIABLE CMG_SANITIZER_RUNTIME OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT IS_ABSOLUTE "${CMG_SANITIZER_RUNTIME}" OR NOT EXISTS "${CMG_SANITIZER_RUNTIME}")
      message(FATAL_ERROR "CMG_SANITIZE: the compiler has no shared runtime ${runtime_file}")
    endif()
    if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      get_filename_component(runtime_dir ${CMG_SANITIZER_RUNTIME} DIRECTORY)
      add_link_options(-shared-libsan -Wl,-rpath,${runtime_dir})
    endif()
  endif()
endif()
# Fuzz targets (fuzz/, docs/reliability.md): clang with libFuzzer; builds the input-reading
# libraries and the targets only.
option(CMG_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp 5.2 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(CMG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CMG_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # UBSan does not recover, so undefined behaviour is a crash the fuzzer keeps.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_subdirectory(models)
  add_subdirectory(bench/harness)
  add_subdirectory(fuzz)
  return()
endif()

add_subdirectory(models)
add_subdirectory(planner)
# sim/ (MuJoCo, FCL, HACD) and render/ (OSMesa) bring the heavy dependencies; the planner
# library builds without them.
option(CMG_BUILD_SIM "Build sim/ (MuJoCo replay, FCL cross-check)" ON)
option(CMG_BUILD_RENDER "Build render/ (OSMesa rendering)" ON)
foreach(dir sim render)
  string(TOUPPER ${dir} DIR_UPPER)
  if(CMG_BUILD_${DIR_UPPER} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
# The benchmark harness (cmg bench) is part of the CLI, independent of CMG_BUILD_BENCH.
add_subdirectory(bench/harness)
add_subdirectory(app)
# The Python package (python/, docs/python.md): a pybind11 module for Debian's python3, built
# when pybind11 and NumPy are installed.
option(CMG_BUILD_PYTHON "Build the Python package (pybind11, NumPy)" ON)
if(CMG_BUILD_PYTHON)
  # The module is a shared object: the libraries it links are compiled position independent,
  # without semantic interposition (calls between them stay direct, as in the executables).
  foreach(lib cmg_models cmg_mesh_repair cmg_geometry cmg_search cmg_ompl cmg_postprocess
              cmg_pipeline cmg_options cmg_sim cmg_render)
    if(TARGET ${lib})
      set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
      target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
    endif()
  endforeach()
  add_subdirectory(python)
endif()

include(cmake/install.cmake)

if(CMG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
  target_link_libraries(cmg_tests PRIVATE cmg_bench)
endif()
if(CMG_BUILD_BENCH)
  find_package(fcl 0.7 REQUIRED)
  find_package(ccd REQUIRED)
  add_subdirectory(bench)
endif()
