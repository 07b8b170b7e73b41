# cmake --install: the `cmg` executable, the libraries (static, position independent), the public
# headers under include/cmg/ (laid out as they include each other:
# "planner/geometry/problem_setup.h"), the built-in scenes and the CMake package `cmg`
# (find_package(cmg), targets cmg::*; docs/install.md). The Python module's rule is in
# python/CMakeLists.txt.
include(CMakePackageConfigHelpers)
set(CMG_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cmg)

# Exported as cmg::<name without cmg_>: cmg::geometry, cmg::search, cmg::postprocess,
# cmg::pipeline; cmg::planner is the umbrella target (planner/CMakeLists.txt).
set(CMG_EXPORTED_TARGETS cmg_models cmg_geometry cmg_search cmg_postprocess cmg_pipeline
    cmg_planner_umbrella)
set(CMG_PACKAGE_HAS_OMPL OFF)
set(CMG_PACKAGE_HAS_SIM OFF)
set(CMG_PACKAGE_HAS_RENDER OFF)
foreach(lib ompl sim render)
  if(TARGET cmg_${lib})
    list(APPEND CMG_EXPORTED_TARGETS cmg_${lib})
    string(TOUPPER ${lib} LIB_UPPER)
    set(CMG_PACKAGE_HAS_${LIB_UPPER} ON)
  endif()
endforeach()
foreach(target ${CMG_EXPORTED_TARGETS})
  if(NOT target STREQUAL "cmg_planner_umbrella")
    string(REGEX REPLACE "^cmg_" "" name ${target})
    set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  endif()
endforeach()

install(TARGETS cmg RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${CMG_EXPORTED_TARGETS} EXPORT cmgTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# Public headers: every header of the exported libraries except the two that only their own
# sources include (fcl_bvh.h needs FCL's headers, sdf_internal.h is the grid builder's).
set(CMG_HEADER_DIRS models planner)
foreach(dir sim render)
  if(TARGET cmg_${dir})
    list(APPEND CMG_HEADER_DIRS ${dir})
  endif()
endforeach()
foreach(dir ${CMG_HEADER_DIRS})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cmg/${dir}
          FILES_MATCHING PATTERN "*.h" PATTERN "fcl_bvh.h" EXCLUDE PATTERN "sdf_internal.h" EXCLUDE)
endforeach()
# The built-in puzzles' scene files (docs/puzzles.md), for `cmg inspect` and C++ callers.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/cmg/scenes
        FILES_MATCHING PATTERN "*.json")

install(EXPORT cmgTargets NAMESPACE cmg:: DESTINATION ${CMG_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/cmgConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmgConfig.cmake
                              INSTALL_DESTINATION ${CMG_INSTALL_CMAKEDIR}
                              PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmgConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmgConfig.cmake ${PROJECT_BINARY_DIR}/cmgConfigVersion.cmake
        DESTINATION ${CMG_INSTALL_CMAKEDIR})
