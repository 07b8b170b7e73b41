# pipeline: the plan pipeline (plan_pipeline.h), what `cmg plan`, the Python package and C++
# callers run after loading a problem: options, searches, post-processing, the report. It runs
# the OMPL baselines too when they are built.
file(GLOB CMG_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(cmg_pipeline STATIC ${CMG_PIPELINE_SOURCES})
target_link_libraries(cmg_pipeline PUBLIC cmg_postprocess)
if(TARGET cmg_ompl)
  target_link_libraries(cmg_pipeline PUBLIC cmg_ompl)
  target_compile_definitions(cmg_pipeline PRIVATE CMG_HAVE_OMPL)
endif()
