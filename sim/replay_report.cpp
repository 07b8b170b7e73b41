// Replay report: JSON (keys documented in docs/replay.md), terminal summary, and the sidecar's
// set-up object read back into a SetupConfig.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <type_traits>

#include "models/error.h"
#include "models/json_integer.h"
#include "sim/replay.h"

namespace cmg::sim {
namespace {

using nlohmann::json;

json finite(double v) {
  return std::abs(v) < 1e299 ? json(v) : json(nullptr);
}

json pose_json(const PoseCheck& p, bool dynamic) {
  json j = {{"index", p.index},
            {"source_index", p.source_index >= 0 ? json(p.source_index) : json(nullptr)},
            {"sdf", p.sdf},
            {"fcl", p.fcl},
            {"fcl_method", p.fcl_overlap ? "pieces_epa" : "mesh_distance"},
            {"mujoco", p.mujoco},
            {"contacts", p.contacts},
            {"disagree", p.disagree}};
  if (p.point_depth == p.point_depth) j["point_depth"] = p.point_depth;
  if (p.dynamic_point_depth == p.dynamic_point_depth)
    j["dynamic_point_depth"] = p.dynamic_point_depth;
  if (dynamic) {
    j["dynamic_tracking"] = p.dynamic_tracking >= 0 ? json(p.dynamic_tracking) : json(nullptr);
    j["dynamic_min_dist"] = finite(p.dynamic_min_dist);
  }
  return j;
}

json dynamic_json(const DynamicResult& d, double to_input) {
  const auto& p = d.final_pose;
  return {{"reached_goal", d.reached_goal},
          {"stuck", d.stuck},
          {"stuck_pose", d.stuck ? json(d.stuck_pose) : json(nullptr)},
          {"final_position", {p.position.x(), p.position.y(), p.position.z()}},
          {"final_quaternion_wxyz",
           {p.orientation.w(), p.orientation.x(), p.orientation.y(), p.orientation.z()}},
          {"final_translation_error", d.final_translation_error},
          {"final_rotation_error", d.final_rotation_error},
          {"max_tracking_translation", d.max_tracking_translation},
          {"max_tracking_translation_input_units", d.max_tracking_translation * to_input},
          {"max_tracking_rotation", d.max_tracking_rotation},
          {"max_penetration", d.max_penetration},
          {"max_penetration_input_units", d.max_penetration * to_input},
          {"max_contact_force", d.max_contact_force},
          {"steps", d.steps},
          {"sim_time", d.sim_time},
          {"seconds", d.seconds},
          {"steps_per_second", d.seconds > 0 ? d.steps / d.seconds : 0.0},
          {"contact_overflows", d.contact_overflows},
          {"capacity_rebuilds", d.capacity_rebuilds},
          {"nconmax", d.nconmax},
          {"njmax", d.njmax},
          {"most_contacts", d.most_contacts},
          {"most_constraint_rows", d.most_constraint_rows},
          {"interrupted", d.interrupted},
          {"diverged", d.diverged}};
}

json review_json(const PointDepthReview& v, double to_input) {
  const bool some = v.worst_pose >= 0, refined = v.refined_worst_after >= 0;
  return {
      {"ran", v.ran},
      {"area_samples", v.area_samples},
      {"points", v.points},
      {"below", v.below},
      {"examined_poses", v.examined},
      {"piece_flagged_poses", v.piece_flagged},
      {"beyond_delta_poses", v.beyond_delta},
      {"confirmed_pose", v.confirmed_pose >= 0 ? json(v.confirmed_pose) : json(nullptr)},
      {"worst_pose", some ? json(v.worst_pose) : json(nullptr)},
      {"max_point_depth", some ? json(std::max(0.0, -v.worst_clearance)) : json(nullptr)},
      {"max_point_depth_input_units",
       some ? json(std::max(0.0, -v.worst_clearance) * to_input) : json(nullptr)},
      {"dynamic_flagged_poses", v.dynamic_flagged},
      {"dynamic_beyond_delta_poses", v.dynamic_beyond_delta},
      {"dynamic_worst_pose",
       v.dynamic_worst_pose >= 0 ? json(v.dynamic_worst_pose) : json(nullptr)},
      {"dynamic_max_point_depth",
       v.dynamic_worst_pose >= 0 ? json(std::max(0.0, -v.dynamic_worst_clearance)) : json(nullptr)},
      {"refine_steps", v.refine_steps},
      {"refine_above", v.refine_above},
      {"refined_motions", v.refined_motions},
      {"refined_poses", v.refined_poses},
      {"refined_beyond_delta", v.refined_beyond_delta},
      {"refined_worst_after", refined ? json(v.refined_worst_after) : json(nullptr)},
      {"refined_worst_t", refined ? json(v.refined_worst_t) : json(nullptr)},
      {"refined_max_point_depth",
       refined ? json(std::max(0.0, -v.refined_worst_clearance)) : json(nullptr)},
      {"refined_max_point_depth_input_units",
       refined ? json(std::max(0.0, -v.refined_worst_clearance) * to_input) : json(nullptr)},
      {"seconds", v.seconds}};
}

template <class T>
void read(const json& j, const char* key, T& out, const std::string& where) {
  if (!j.contains(key)) return;
  const json& v = j.at(key);
  // Integers must be integers that fit: 4294967536 wrapped to 240, 2.5 was cut to 2 and -1
  // became 2^64 - 1, silently.
  bool fits = true;
  if constexpr (std::is_same_v<T, int>)
    fits = integer_in(v, INT_MIN, INT_MAX).has_value();
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    fits = is_non_negative_integer(v);
  if (!fits)
    throw InputError("sidecar setup." + where + key + " must be an integer that fits, got " +
                     v.dump());
  try {
    out = v.get<T>();
  } catch (const json::exception&) {
    throw InputError("sidecar setup: '" + where + key + "' has the wrong type: " + v.dump());
  }
}

}  // namespace

json to_json(const ReplayReport& r) {
  const double to_input = 1.0 / r.scale;
  json poses = json::array();
  json flagged = json::array();
  for (const auto& p : r.poses) {
    poses.push_back(pose_json(p, r.dynamic.ran));
    if (p.disagree) flagged.push_back(p.index);
  }
  json agreement = json::array();
  for (const auto& a : r.agreement)
    agreement.push_back({{"pair", a.a + "-" + a.b},
                         {"compared", a.compared},
                         {"disagreements", a.disagreements},
                         {"mean_abs_difference", a.mean_abs},
                         {"max_abs_difference", a.max_abs},
                         {"mean_difference", a.bias}});
  json j = {{"format", "cmg-replay-1"},
            {"verdict", r.verdict},
            {"failures", r.failures},
            {"warnings", r.warnings},
            {"problem", r.problem},
            {"units",
             {{"lengths", "normalized (the planner's units) unless a key ends in _input_units"},
              {"input_units_per_normalized_unit", to_input}}},
            {"delta", r.delta},
            {"allowance_pieces", r.allowance_pieces},
            {"path_poses", r.path_poses},
            {"pose_count", r.poses.size()},
            {"max_penetration_sdf", r.max_penetration_sdf},
            {"max_penetration_fcl", r.max_penetration_fcl},
            {"max_penetration_mujoco", r.max_penetration_mujoco},
            {"input_units",
             {{"max_penetration_sdf", r.max_penetration_sdf * to_input},
              {"max_penetration_fcl", r.max_penetration_fcl * to_input},
              {"max_penetration_mujoco", r.max_penetration_mujoco * to_input},
              {"delta", r.delta * to_input}}},
            {"disagreements", r.disagreements},
            {"disagreement_poses", flagged},
            {"agreement", agreement},
            {"point_depth_review", review_json(r.point_review, to_input)},
            {"decomposition",
             {{"static", to_json(r.static_fidelity, to_input)},
              {"moving", to_json(r.moving_fidelity, to_input)}}},
            {"mujoco",
             {{"narrowphase", r.narrowphase},
              {"static_geoms", r.scene.static_geoms},
              {"moving_geoms", r.scene.moving_geoms},
              {"static_bodies", r.scene.static_bodies},
              {"moving_bodies", r.scene.moving_bodies},
              {"nconmax", r.scene.nconmax},
              {"njmax", r.scene.njmax},
              {"initial_nconmax", r.capacity.initial_nconmax},
              {"contact_buffer_rebuilds", r.capacity.rebuilds},
              {"rechecked_poses", r.capacity.rechecked_poses},
              {"most_contacts", r.capacity.most_contacts}}},
            {"timing",
             {{"decomposition_seconds", r.decomposition_seconds},
              {"model_seconds", r.model_seconds},
              {"kinematic_seconds", r.kinematic_seconds},
              {"sdf_cpu_seconds", r.sdf_seconds},
              {"mujoco_cpu_seconds", r.mujoco_seconds},
              {"fcl_cpu_seconds", r.fcl_seconds}}},
            {"poses", poses}};
  if (r.dynamic.ran) {
    j["reached_goal"] = r.dynamic.reached_goal;
    j["dynamic"] = dynamic_json(r.dynamic, to_input);
  }
  if (r.strict) j["strict_certificate"] = to_json(r.certificate, r.scale);
  return j;
}

std::string summary(const ReplayReport& r) {
  const double k = 1.0 / r.scale;
  std::string s;
  char b[512];
  std::snprintf(b, sizeof b, "replay %s: %s (%zu poses checked, %d from the path)\n",
                r.problem.value("name", std::string("?")).c_str(),
                r.verdict == "pass"   ? "PASS"
                : r.verdict == "fail" ? "FAIL"
                                      : "INTERRUPTED",
                r.poses.size(), r.path_poses);
  s += b;
  std::snprintf(b, sizeof b,
                "  max penetration (normalized | input units): SDF %.4g | %.4g, FCL %.4g | %.4g, "
                "MuJoCo %.4g | %.4g; allowed %.4g (+ piece bulge: %.4g)\n",
                r.max_penetration_sdf, r.max_penetration_sdf * k, r.max_penetration_fcl,
                r.max_penetration_fcl * k, r.max_penetration_mujoco, r.max_penetration_mujoco * k,
                r.delta, r.allowance_pieces);
  s += b;
  s += "  agreement near contact:";
  for (const auto& a : r.agreement) {
    std::snprintf(b, sizeof b, " %s-%s %d poses, max |diff| %.3g;", a.a.c_str(), a.b.c_str(),
                  a.compared, a.max_abs);
    s += b;
  }
  std::snprintf(b, sizeof b, " %d poses disagree\n", r.disagreements);
  s += b;
  std::snprintf(b, sizeof b,
                "  pieces: static %d (bulge %.2g), moving %d (bulge %.2g); checks %.2f s\n",
                r.static_fidelity.pieces, r.static_fidelity.max_bulge, r.moving_fidelity.pieces,
                r.moving_fidelity.max_bulge, r.kinematic_seconds);
  s += b;
  if (r.capacity.rebuilds > 0) {
    std::snprintf(b, sizeof b,
                  "  MuJoCo: up to %ld contacts at one pose, more than the first contact buffer "
                  "(%d): %d poses checked again with a buffer of %d\n",
                  r.capacity.most_contacts, r.capacity.initial_nconmax, r.capacity.rechecked_poses,
                  r.scene.nconmax);
    s += b;
  }
  if (r.dynamic.ran) {
    const auto& d = r.dynamic;
    std::snprintf(b, sizeof b,
                  "  dynamic: %s, final error %.3g, max tracking %.3g (%.3g rad), max penetration "
                  "%.3g, max contact force %.3g, %ld steps in %.2f s\n",
                  d.reached_goal ? "reached the goal"
                  : d.diverged   ? "DIVERGED"
                  : d.stuck      ? "STUCK"
                                 : "missed the goal",
                  d.final_translation_error, d.max_tracking_translation, d.max_tracking_rotation,
                  d.max_penetration, d.max_contact_force, d.steps, d.seconds);
    s += b;
  }
  if (r.strict) {
    const CertificationReport& c = r.certificate;
    std::snprintf(b, sizeof b,
                  "  strict (FCL, raw meshes): %s; %zu poses, %zu motions (%zu continuous, %zu "
                  "discrete at %.3g), %zu colliding poses, %zu colliding motions, min distance "
                  "%.4g | %.4g, %.2f s\n",
                  c.certified ? "certified" : "CONTACT", c.poses, c.motions, c.continuous_motions,
                  c.discrete_motions, c.resolution, c.colliding_poses, c.colliding_motions,
                  std::isfinite(c.min_distance) ? c.min_distance : 0.0,
                  std::isfinite(c.min_distance) ? c.min_distance * k : 0.0, c.seconds);
    s += b;
  }
  const PointDepthReview& v = r.point_review;
  if (v.ran) {
    std::snprintf(b, sizeof b,
                  "  exact point depth (%zu points) at the %d poses some checker puts beyond %.2g "
                  "delta: max %.4g, %d beyond delta; %d with a piece depth beyond the allowance\n",
                  v.points, v.examined, v.below, std::max(0.0, -v.worst_clearance), v.beyond_delta,
                  v.piece_flagged);
    s += b;
    if (v.refined_motions > 0) {
      std::snprintf(b, sizeof b,
                    "  exact point depth between poses (%d interpolants on the %d motions next to "
                    "the poses deeper than %.2g delta): max %.4g, %d beyond delta\n",
                    v.refined_poses, v.refined_motions, v.refine_above,
                    std::max(0.0, -v.refined_worst_clearance), v.refined_beyond_delta);
      s += b;
    }
  }
  for (const auto& f : r.failures) s += "  failure: " + f + "\n";
  for (const auto& w : r.warnings) s += "  warning: " + w + "\n";
  return s;
}

SetupConfig setup_from_json(const json& setup) {
  SetupConfig c;
  if (setup.is_null()) return c;
  if (!setup.is_object()) throw InputError("sidecar 'setup' must be an object");
  if (setup.contains("sdf")) {
    const json& s = setup["sdf"];
    read(s, "resolution", c.sdf.resolution, "sdf.");
    read(s, "padding", c.sdf.padding, "sdf.");
    read(s, "band_voxels", c.sdf.band_voxels, "sdf.");
    read(s, "threads", c.sdf.threads, "sdf.");
  }
  if (setup.contains("oracle")) {
    read(setup["oracle"], "delta", c.oracle.delta, "oracle.");
    read(setup["oracle"], "reverse", c.oracle.reverse, "oracle.");
  }
  read(setup, "samples", c.samples, "");
  read(setup, "sample_seed", c.sample_seed, "");
  // The plan's sample set, so the replay's SDF checker reads what the planner read (without
  // them a plan with --feature-samples false would be replayed with them on).
  read(setup, "feature_samples", c.feature_samples, "");
  read(setup, "crease_angle_deg", c.features.crease_angle_deg, "");
  read(setup, "edge_spacing", c.features.edge_spacing, "");
  std::string cache;
  read(setup, "cache_dir", cache, "");
  c.cache_dir = cache;
  validate(c, false);
  return c;
}

}  // namespace cmg::sim
