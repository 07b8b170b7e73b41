# The install test (tests/CMakeLists.txt, docs/install.md): installs the build into a fresh
# prefix, builds this folder's consumer project against it and checks that the F it prints at
# the puzzle's start is, digit for digit, what the build tree's `cmg inspect --json` reports.
# -D: BUILD_DIR, CMG_EXE, CONSUMER_DIR, WORK_DIR, LIBDIR (CMAKE_INSTALL_LIBDIR), GENERATOR,
# CXX_COMPILER, CXX_LAUNCHER.
set(prefix ${WORK_DIR}/prefix)
set(consumer_build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${prefix} ${consumer_build})

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "${what} failed (${code}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

run_checked("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(file bin/cmg include/cmg/planner/geometry/problem_setup.h include/cmg/models/problem.h
             ${LIBDIR}/cmake/cmg/cmgConfig.cmake
             ${LIBDIR}/cmake/cmg/cmgConfigVersion.cmake ${LIBDIR}/cmake/cmg/cmgTargets.cmake
             share/cmg/scenes/ring_on_rod.json)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${prefix}/${file}")
  endif()
endforeach()
run_checked("installed cmg --version" ${prefix}/bin/cmg --version)

set(launcher)
if(CXX_LAUNCHER)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${CXX_LAUNCHER})
endif()
run_checked("configuring the consumer" ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${consumer_build}
            -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
            ${launcher} -DCMAKE_PREFIX_PATH=${prefix})
run_checked("building the consumer" ${CMAKE_COMMAND} --build ${consumer_build})

# A small set-up, the same for both: the number depends on it, not on which program computes it.
set(scene ${prefix}/share/cmg/scenes/ring_on_rod.json)
run_checked("the consumer" ${consumer_build}/start_clearance ${scene} 64 2000)
if(NOT run_output MATCHES "ring_on_rod start F = ([^\n]+)")
  message(FATAL_ERROR "the consumer printed no start F:\n${run_output}")
endif()
set(consumer_f ${CMAKE_MATCH_1})
run_checked("cmg inspect" ${CMG_EXE} inspect ${scene} --json --sdf-resolution 64 --samples 2000
            --no-cache)
# The number as inspect wrote it (string(JSON) would re-format it with 17 digits).
if(NOT run_output MATCHES "\"start\": {[^}]*\"clearance\": ([^,\n]+)")
  message(FATAL_ERROR "cmg inspect --json gave no start clearance:\n${run_output}")
endif()
set(inspect_f ${CMAKE_MATCH_1})
if(NOT consumer_f STREQUAL inspect_f)
  message(FATAL_ERROR "start F: the installed library gives ${consumer_f}, cmg inspect ${inspect_f}")
endif()
message(STATUS "start F = ${consumer_f} from the installed package and from cmg inspect")
