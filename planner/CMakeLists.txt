# planner: one library per stage of the data flow, each linking only the ones before it:
#   geometry/    (cmg_geometry)     chart and metric, SDF grids, clearance oracle, exact depth
#   search/      (cmg_search)       sampler, contact-aware extender, tree, CMG-RRT / TR-RRT / RRT;
#                (cmg_ompl)         the OMPL baselines (optional: CMG_BUILD_OMPL)
#   postprocess/ (cmg_postprocess)  shortcut, exact repair, FCL certificate of a path
#   pipeline/    (cmg_pipeline)     options, the plan pipeline, its report
add_subdirectory(geometry)
add_subdirectory(search)
add_subdirectory(postprocess)
add_subdirectory(pipeline)

# cmg::planner: what a C++ caller links to load a problem, query the clearance oracle and plan
# (all four libraries; the installed package's umbrella target, docs/install.md).
add_library(cmg_planner_umbrella INTERFACE)
target_link_libraries(cmg_planner_umbrella INTERFACE cmg_pipeline cmg_postprocess cmg_search
                      cmg_geometry cmg_models)
set_target_properties(cmg_planner_umbrella PROPERTIES EXPORT_NAME planner)
add_library(cmg::planner ALIAS cmg_planner_umbrella)
