#include "planner/pipeline/planner_json.h"

#include <algorithm>
#include <cmath>

#include "models/memory_usage.h"

namespace cmg {

nlohmann::json to_json(const ExtendConfig& c) {
  return {{"eta", c.eta},
          {"max_steps", c.max_steps},
          {"contact_aware", c.contact_aware},
          {"tangent_cone", c.tangent_cone},
          {"equality_rescue", c.equality_rescue},
          {"clustering", to_string(c.clustering)},
          {"max_clusters", c.max_clusters},
          {"cluster_cosine", c.cluster_cosine},
          {"node_margin", c.node_margin},
          {"deep_margin", c.deep_margin},
          {"retract_iterations", c.retract_iterations},
          {"retract_target", c.retract_target},
          {"retraction", to_string(c.retraction)},
          {"step_halvings", c.step_halvings},
          {"section_search", c.section_search},
          {"reverse_contacts", c.reverse_contacts},
          {"min_progress", c.min_progress}};
}

nlohmann::json to_json(const PlannerConfig& c) {
  return {{"planner", c.planner},
          {"sampler", c.sampler},
          {"time_limit", c.time_limit},
          {"max_iterations", c.max_iterations},
          {"seed", c.seed},
          {"threads", c.threads},
          {"batch", c.batch},
          {"extend", to_json(c.extend)},
          {"initial_refines", c.initial_refines},
          {"refine_factor", c.refine_factor},
          {"refine_scale", c.refine_scale},
          {"rotation_interval", c.rotation_interval},
          {"neighbor_frame", c.neighbor_frame},
          {"neighbor_switch", c.neighbor_switch},
          {"workspace", c.workspace},
          {"workspace_box", c.workspace_box
                                ? nlohmann::json{{"lo",
                                                  {c.workspace_box->lo.x(), c.workspace_box->lo.y(),
                                                   c.workspace_box->lo.z()}},
                                                 {"hi",
                                                  {c.workspace_box->hi.x(), c.workspace_box->hi.y(),
                                                   c.workspace_box->hi.z()}}}
                                : nlohmann::json(nullptr)},
          {"goal_bias", c.goal_bias},
          {"uniform_fraction", c.uniform_fraction},
          {"local_fraction", c.local_fraction},
          {"local_cell", c.local_cell},
          {"local_radius", c.local_radius},
          {"box_measure", c.box_measure},
          {"manifold_steps", c.manifold_steps},
          {"lazy_edges", c.lazy_edges},
          {"lazy_repair_depth", c.lazy_repair_depth},
          {"max_boxes", c.max_boxes},
          {"memory_limit", c.memory_limit},
          {"path_resolution", c.path_resolution},
          {"goal_test", c.goal_test}};
}

nlohmann::json memory_json(const PlanStats& s) {
  auto per_million = [](std::size_t bytes, std::size_t count) {
    return count ? nlohmann::json(1e6 * static_cast<double>(bytes) / static_cast<double>(count))
                 : nlohmann::json(nullptr);
  };
  const std::size_t peak = peak_resident_bytes();
  return {{"limit_reached", s.memory_limit_reached},
          {"peak_resident_bytes", peak},
          {"address_space_bytes", address_space_bytes()},
          {"peak_resident_mb", static_cast<double>(peak) / (1024.0 * 1024.0)},
          {"tree_bytes", s.tree_bytes},
          {"box_bytes", s.box_bytes},
          {"bytes_per_million_nodes", per_million(s.tree_bytes, s.nodes)},
          {"bytes_per_million_boxes", per_million(s.box_bytes, s.boxes)}};
}

nlohmann::json to_json(const PlanStats& s) {
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : s.levels)
    levels.push_back({{"level", l.level},
                      {"axis", l.axis},
                      {"tested", l.tested},
                      {"kept", l.kept},
                      {"seconds", l.seconds},
                      {"diagonal", l.diagonal}});
  return {{"iterations", s.iterations},
          {"nodes", s.nodes},
          {"goal_attempts", s.goal_attempts},
          {"rotations", s.rotations},
          {"neighbor_switch_iteration", s.neighbor_switch_iteration},
          {"lazy_certified", s.lazy_certified},
          {"lazy_failures", s.lazy_failures},
          {"lazy_repaired", s.lazy_repaired},
          {"repair_nodes", s.repair_nodes},
          {"dead_nodes", s.dead_nodes},
          {"boxes", s.boxes},
          {"tree_bytes", s.tree_bytes},
          {"box_bytes", s.box_bytes},
          {"refine_level", s.refine_level},
          {"refine_seconds", s.refine_seconds},
          {"refine_work", s.refine_work},
          {"expand_work", s.expand_work},
          {"search_seconds", s.search_seconds},
          {"best_goal_distance", s.best_goal_distance},
          {"explored_cells", s.explored_cells},
          {"farthest_translation", s.farthest_translation},
          {"farthest_rotation", s.farthest_rotation},
          {"extensions", s.extend.extensions},
          {"steps", s.extend.steps},
          {"contact_steps", s.extend.contact_steps},
          {"retractions", s.extend.retractions},
          {"retraction_failures", s.extend.retraction_failures},
          {"deep_nodes", s.extend.deep_nodes},
          {"section_searches", s.extend.section_searches},
          {"section_rescues", s.extend.section_rescues},
          {"adam_rescues", s.extend.adam_rescues},
          {"equality_rescues", s.extend.equality_rescues},
          {"edge_failures", s.extend.edge_failures},
          {"eager_edges", s.extend.eager_edges},
          {"edges_checked", s.extend.edges.edges},
          {"edge_oracle_checks", s.extend.edges.checks},
          {"oracle_queries", s.extend.oracle_queries},
          {"oracle_sphere_tests", s.extend.oracle_spheres},
          {"oracle_points", s.extend.oracle_points},
          {"oracle_reused_points", s.extend.oracle_reused_points},
          {"levels", levels}};
}

nlohmann::json to_json(const ExactPathCheck& c, const ExactPathConfig& config, double delta,
                       double scale) {
  const bool any = c.poses_checked > 0;
  const double depth = any ? std::max(0.0, -c.min_depth) : 0.0;
  return {{"max_penetration", depth / scale},
          {"max_penetration_normalized", depth},
          {"within_delta", !any || c.min_depth > -delta},
          {"worst_pose", any ? nlohmann::json(c.worst_pose) : nlohmann::json(nullptr)},
          {"poses_checked", c.poses_checked},
          {"max_grid_excess", c.max_grid_excess / scale},
          {"area_samples", config.area_samples},
          {"check_below", config.check_below},
          {"seconds", c.seconds}};
}

nlohmann::json to_json(const ExactRepairStats& s, const ExactRepairConfig& config, double scale) {
  auto depth = [&](double d) {
    return std::isfinite(d) ? nlohmann::json(d / scale) : nlohmann::json(nullptr);
  };
  return {{"target", config.target},
          {"poses_checked", s.poses_checked},
          {"flagged", s.flagged},
          {"repaired", s.repaired},
          {"improved", s.improved},
          {"unconverged", s.unconverged},
          {"edges_rejected", s.edges_rejected},
          {"worst_before", depth(s.worst_before)},
          {"worst_after", depth(s.worst_after)},
          {"passes", s.passes},
          {"midpoints_checked", s.midpoints_checked},
          {"midpoints_inserted", s.midpoints_inserted},
          {"midpoints_repaired", s.midpoints_repaired},
          {"resolution_inserted", s.resolution_inserted},
          {"max_edge_normalized", config.max_edge},
          {"edges_scanned", s.edges_scanned},
          {"edges_uncertified", s.edges_uncertified},
          {"edge_bound", depth(s.edge_bound)},
          {"deepest_interpolant", depth(s.deepest_interpolant)},
          {"edge_limit", config.edge_limit},
          {"edge_levels", config.edge_levels},
          {"max_move", config.max_move},
          {"area_samples", config.measure.area_samples},
          {"interrupted", s.interrupted},
          {"seconds", s.seconds}};
}

nlohmann::json repair_json(const MeshRepairReport& r) {
  return {{"changed", r.changed},
          {"open_edges_before", r.open_edges_before},
          {"nonmanifold_edges_before", r.nonmanifold_edges_before},
          {"misoriented_edges_before", r.misoriented_edges_before},
          {"components", r.components},
          {"closed_components", r.closed_components},
          {"reoriented_triangles", r.reoriented_triangles},
          {"snapped_vertices", r.snapped_vertices},
          {"snap_tolerance", r.snap_tolerance},
          {"stitched_edges", r.stitched_edges},
          {"degenerate_triangles", r.degenerate_triangles},
          {"filled_holes", r.filled_holes},
          {"hole_triangles", r.hole_triangles},
          {"merged_shells", r.merged_shells},
          {"failed_unions", r.failed_unions},
          {"enclosed_share", r.enclosed_share},
          {"seconds", r.seconds}};
}

nlohmann::json mesh_json(const MeshReport& r) {
  return {{"source", r.source},
          {"triangles", r.triangles},
          {"vertices", r.vertices},
          {"input_triangles", r.input_triangles},
          {"welded_vertices", r.welded_vertices},
          {"degenerate_triangles", r.degenerate_triangles},
          {"duplicate_triangles", r.duplicate_triangles},
          {"twin_triangles", r.twin_triangles},
          {"open_edges", r.open_edges},
          {"nonmanifold_edges", r.nonmanifold_edges},
          {"misoriented_edges", r.misoriented_edges},
          {"watertight", r.watertight()},
          {"closed", r.closed()},
          {"sign", to_string(r.sign)},
          {"repair", repair_json(r.repair)},
          {"area", r.area},
          {"volume", r.volume}};
}

}  // namespace cmg
