// `cmg plan`'s post-processing and checks of one search's path.
#include "planner/pipeline/plan_postprocess.h"

#include <chrono>
#include <cmath>

#include "models/stop_flag.h"
#include "planner/geometry/exact_depth.h"
#include "planner/pipeline/planner_json.h"
#include "planner/postprocess/exact_repair.h"

namespace cmg {

using nlohmann::json;

Processed postprocess(const PreparedProblem& p, const StateValidity& sv, const PlanOptions& o,
                      const std::vector<Config>& search_path, std::uint64_t seed,
                      const std::atomic<bool>* stop, const PathCertifier* certifier) {
  const Normalization& norm = p.normalized.normalization;
  const int threads =
      o.setup.config.sdf.threads;  // PlannerConfig::threads, as resolve_planner sets it
  const bool pose_goal = o.planner.goal_test != "disassembled";
  const auto t_post = std::chrono::steady_clock::now();
  Processed out;
  out.strict = certifier != nullptr;
  std::vector<Config> path = search_path;
  const std::size_t raw = path.size();
  const int shortcuts = shortcut(path, sv, o.shortcut_attempts, seed ^ 0xabcdefULL, stop);
  path = densify_chart(path, sv, o.output_resolution);
  double deepest_interpolant = INFINITY;  // the repair's last edge scans (normalized)
  // Strict mode: the exact repair and check measure penetration against delta; the certificate
  // below replaces them.
  if (!out.strict && o.repair.target > 0 && o.exact.area_samples > 0 && !stop_requested(stop)) {
    ExactRepairConfig rc = o.repair;
    rc.measure = o.exact;
    rc.max_edge = o.output_resolution;
    const ExactRepairStats rs = repair_exact_depth(p, sv, path, rc, threads, stop);
    deepest_interpolant = rs.deepest_interpolant;
    out.repair_json = to_json(rs, rc, norm.scale);
  }
  std::vector<Pose> normalized;
  for (const auto& q : path) normalized.push_back(config_to_pose(q));
  normalized.front() = p.normalized.start;
  if (pose_goal) normalized.back() = p.normalized.goal;
  auto finish = [&] {
    for (const auto& q : normalized) out.path.poses.push_back(norm.to_world(q));
    double translation = 0;
    for (std::size_t i = 1; i < out.path.poses.size(); ++i)
      translation += (out.path.poses[i].position - out.path.poses[i - 1].position).norm();
    out.path_json = {{"poses", out.path.poses.size()},
                     {"planner_configurations", raw},
                     {"shortcuts", shortcuts},
                     {"length_chart_normalized", chart_length(path)},
                     {"length_translation", translation}};
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_post).count();
    return out;
  };
  // Ctrl-C: the path so far is valid on the grid (each step keeps that), but not all checked, so
  // it is written and not called solved.
  auto interrupted = [&](const std::string& what) {
    out.interrupted = true;
    out.message = "interrupted during post-processing: the path is written, but " + what;
    return finish();
  };
  if (stop_requested(stop)) return interrupted("it was not re-validated or checked exactly");
  const Revalidation rv = revalidate(normalized, *p.oracle, o.validation_resolution);
  // The grids' clearance: strict mode's oracle reads it minus its offset (valid: above margin).
  const double min_clearance = rv.min_clearance + (out.strict ? p.oracle->config().offset : 0.0);
  out.max_penetration = std::max(0.0, -min_clearance) / norm.scale;
  out.reval_json = {{"valid", rv.valid},
                    {"min_clearance", min_clearance / norm.scale},
                    {"min_clearance_normalized", min_clearance},
                    {"worst_pose", rv.worst_pose},
                    {"checks", rv.checks},
                    {"resolution_normalized", rv.resolution}};
  if (out.strict) {
    CertifierConfig cc = o.certify;
    cc.threads = threads;
    const CertificationReport cr = certifier->certify(normalized, cc, stop);
    if (cr.interrupted)
      return interrupted(std::string("its FCL certificate did not finish (dense re-validation ") +
                         (rv.valid ? "passed)" : "FAILED)"));
    out.certified = cr.certified;
    out.certificate_json = to_json(cr, norm.scale);
    if (!cr.certified)
      out.message = "the path failed the strict FCL certificate (" +
                    std::to_string(cr.colliding_poses) + " colliding poses, " +
                    std::to_string(cr.colliding_motions) + " colliding motions" +
                    (cr.start_nested ? ", the parts nested at the start" : "") + ")";
  } else if (o.exact.area_samples > 0) {
    const ExactPathCheck ec = exact_path_check(p, normalized, o.exact, threads, stop);
    if (ec.interrupted)
      return interrupted(std::string("its exact check did not finish (dense re-validation ") +
                         (rv.valid ? "passed)" : "FAILED)"));
    // A point between two poses that the repair's edge scan measured beyond delta makes the
    // path beyond delta too (replay interpolates between the poses and would fail it).
    const double delta = p.oracle->config().delta, accept = o.exact_accept * delta;
    const bool between = deepest_interpolant < -accept;
    out.exact_within = (ec.poses_checked == 0 || ec.min_depth > -accept) && !between;
    out.exact_depth =
        std::max(ec.poses_checked > 0 ? -ec.min_depth : 0.0, between ? -deepest_interpolant : 0.0);
    out.exact_json = to_json(ec, o.exact, delta, norm.scale);
    out.exact_json["within_delta"] = out.exact_within;  // with the --exact-accept margin
    out.exact_json["accept"] = o.exact_accept;
    out.exact_json["interpolant_beyond_delta"] = between;
  }
  out.revalidated = rv.valid;
  if (!rv.valid && out.certified)
    out.message =
        "certified by FCL; the dense re-validation read the grids' clearance below the "
        "margin between poses (min " +
        std::to_string(min_clearance) + " normalized)";
  else if (!rv.valid && out.message.empty())
    out.message = "the path failed dense re-validation (min clearance " +
                  std::to_string(min_clearance) + " normalized)";
  return finish();
}

json attempt_json(std::uint64_t seed, const PlanResult& r, const Processed& p) {
  json j = {{"seed", seed},
            {"status", to_string(r.status)},
            {"search_s", r.stats.refine_seconds + r.stats.search_seconds},
            {"postprocess_s", p.seconds},
            {"iterations", r.stats.iterations},
            {"solved", p.solved()},
            {"revalidated", p.revalidated},
            {"exact_within_delta", p.exact_json.is_null() ? json(nullptr) : json(p.exact_within)},
            {"exact_max_penetration_normalized",
             p.exact_json.is_null() ? json(nullptr) : json(p.exact_depth)}};
  if (p.strict) j["certified"] = p.certified;
  return j;
}

std::string tree_text(const PlanResult& result, const Normalization& norm, const PathFrame& frame) {
  std::string text = "# cmg tree: parent x y z qx qy qz qw (input units, pose frame " + frame.name +
                     "; parent -1 = start)\n";
  char line[256];
  for (std::size_t i = 0; i < result.tree.size(); ++i) {
    const Pose w = frame.to_file(norm.to_world(config_to_pose(result.tree[i])));
    const Eigen::Quaterniond& r = w.orientation;
    std::snprintf(line, sizeof line, "%d %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                  result.tree_parent[i], w.position.x(), w.position.y(), w.position.z(), r.x(),
                  r.y(), r.z(), r.w());
    text += line;
  }
  return text;
}

}  // namespace cmg
