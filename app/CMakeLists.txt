file(GLOB CMG_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TARGET cmg_sim)
  list(REMOVE_ITEM CMG_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cmd_replay.cpp)
endif()
if(NOT TARGET cmg_render)
  list(REMOVE_ITEM CMG_APP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cmd_render.cpp)
endif()
# The option tables (options.cpp, plan_options.cpp, replay_options.cpp): the command line's and the Python
# package's (python/), so both read the same names, defaults and help texts.
set(CMG_OPTION_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/options.cpp ${CMAKE_CURRENT_SOURCE_DIR}/plan_options.cpp)
# replay_options.cpp: with the sim library only.
list(REMOVE_ITEM CMG_APP_SOURCES ${CMG_OPTION_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/replay_options.cpp)
if(TARGET cmg_sim)
  list(APPEND CMG_OPTION_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/replay_options.cpp)
endif()
add_library(cmg_options STATIC ${CMG_OPTION_SOURCES})
target_link_libraries(cmg_options PUBLIC cmg_pipeline CLI11::CLI11)
if(TARGET cmg_sim)
  target_link_libraries(cmg_options PUBLIC cmg_sim)
endif()
add_executable(cmg ${CMG_APP_SOURCES})
target_link_libraries(cmg PRIVATE cmg_options cmg_pipeline cmg_bench CLI11::CLI11)
# `cmg bench run --preset` reads the shared benchmark instances from here by default.
target_compile_definitions(cmg PRIVATE
  CMG_DEFAULT_DATASET_DIR="${PROJECT_SOURCE_DIR}/../shared/datasets/rotational"
  # `cmg view` reads the page code and three.js from here when not beside the executable.
  CMG_SOURCE_VIEWER_DIR="${PROJECT_SOURCE_DIR}/viewer")
# The README promises the executable at build/cmg.
set_target_properties(cmg PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Subcommands of optional libraries register only when the library is built.
if(TARGET cmg_sim)
  target_link_libraries(cmg PRIVATE cmg_sim)
  target_compile_definitions(cmg PRIVATE CMG_HAVE_SIM)
endif()
if(TARGET cmg_render)
  target_link_libraries(cmg PRIVATE cmg_render)
  target_compile_definitions(cmg PRIVATE CMG_HAVE_RENDER)
endif()
if(TARGET cmg_ompl)
  target_link_libraries(cmg PRIVATE cmg_ompl)
  target_compile_definitions(cmg PRIVATE CMG_HAVE_OMPL)
endif()
