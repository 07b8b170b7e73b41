// `cmg inspect`: load a problem, report its meshes, normalization, SDF build and the start and
// goal clearance.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/options.h"
#include "models/mesh_repair.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"

namespace cmg::app {
namespace {

using nlohmann::json;

struct InspectOptions {
  std::string problem_file;
  bool json_output = false;
  SetupOptions setup;
};

json sdf_json(const SdfGrid& g, const SdfBuildStats& s) {
  return {{"dims", {g.dims()[0], g.dims()[1], g.dims()[2]}},
          {"spacing", g.spacing()},
          {"band", g.band()},
          {"far_error_bound", g.far_error_bound()},
          {"lipschitz", g.lipschitz()},
          {"memory_mb", g.memory_bytes() / 1e6},
          {"seconds", s.seconds},
          {"band_seconds", s.band_seconds},
          {"sign_seconds", s.sign_seconds},
          {"far_seconds", s.far_seconds},
          {"band_nodes", s.band_nodes},
          {"sign_disagreements", s.sign_disagreements},
          {"sign", to_string(s.sign)},
          {"winding_evaluations", s.winding_evaluations},
          {"cache_hit", s.cache_hit},
          {"cache_file", s.cache_file}};
}

json clearance_json(const PreparedProblem& p, const Pose& pose) {
  const auto iso = pose.isometry();
  const double f = p.oracle->clearance(iso);
  const double r = p.oracle->reverse_clearance(iso);
  const double combined = p.oracle->combined_clearance(iso);
  std::vector<Contact> contacts;
  p.oracle->contacts(pose_to_config(pose), contacts);
  const double scale = p.normalized.normalization.scale;
  json j = {{"clearance", f},
            {"clearance_input_units", f / scale},
            {"combined_clearance", combined},
            {"valid", p.oracle->is_valid(iso)},
            {"contacts", contacts.size()}};
  j["reverse_clearance"] = std::isfinite(r) ? json(r) : json(nullptr);
  if (combined <= -p.oracle->config().delta) j["penetration_input_units"] = -combined / scale;
  return j;
}

json vector_json(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

json box_json(const std::optional<Eigen::AlignedBox3d>& b) {
  if (!b) return nullptr;
  return {{"min", vector_json(b->min())}, {"max", vector_json(b->max())}};
}

// What a problem file says beyond the parts and poses: the path files' frame, OMPL.app's volume
// and [benchmark] defaults, and the keys that are read but not used.
json problem_file_json(const Problem& p, const NormalizedProblem& n) {
  auto optional = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  return {{"pose_frame", p.path_frame.name},
          {"pose_frame_offset", vector_json(p.path_frame.offset)},
          {"volume", box_json(p.position_bounds)},
          {"centroid_bounds_normalized", box_json(n.centroid_bounds)},
          {"time_limit", optional(p.time_limit)},
          {"mem_limit", optional(p.mem_limit)},
          {"run_count", optional(p.run_count)},
          {"ignored_keys", p.ignored_keys}};
}

void print_problem_file(const json& pr) {
  if (pr["pose_frame"] != "mesh") {
    const auto& c = pr["pose_frame_offset"];
    std::printf(
        "frame     path poses in %s: the robot mesh shifted by its vertex mean (%.9g %.9g %.9g)\n",
        pr["pose_frame"].get<std::string>().c_str(), c[0].get<double>(), c[1].get<double>(),
        c[2].get<double>());
  }
  if (!pr["volume"].is_null()) {
    const auto &lo = pr["volume"]["min"], &hi = pr["volume"]["max"];
    const auto &nlo = pr["centroid_bounds_normalized"]["min"],
               &nhi = pr["centroid_bounds_normalized"]["max"];
    std::printf(
        "volume    state position in [%.6g, %.6g] x [%.6g, %.6g] x [%.6g, %.6g]; sampling box of "
        "the centroid (normalized) [%.4g, %.4g] x [%.4g, %.4g] x [%.4g, %.4g]\n",
        lo[0].get<double>(), hi[0].get<double>(), lo[1].get<double>(), hi[1].get<double>(),
        lo[2].get<double>(), hi[2].get<double>(), nlo[0].get<double>(), nhi[0].get<double>(),
        nlo[1].get<double>(), nhi[1].get<double>(), nlo[2].get<double>(), nhi[2].get<double>());
  }
  if (!pr["time_limit"].is_null())
    std::printf(
        "benchmark time limit %.6g s (the default of plan --time-limit and of bench runs)\n",
        pr["time_limit"].get<double>());
  for (const auto& key : pr["ignored_keys"])
    std::printf("ignored   %s\n", key.get<std::string>().c_str());
}

void print_human(const json& j) {
  const auto& pr = j["problem"];
  std::printf("problem   %s (%s)\n", pr["name"].get<std::string>().c_str(),
              pr["file"].get<std::string>().c_str());
  print_problem_file(pr);
  for (const char* part : {"static", "moving"}) {
    const auto& m = j["meshes"][part];
    std::printf("%-9s %zu triangles, %zu vertices, %s", part, m["triangles"].get<std::size_t>(),
                m["vertices"].get<std::size_t>(),
                m["watertight"].get<bool>() ? "watertight" : "NOT watertight");
    if (!m["watertight"].get<bool>())
      std::printf(" (%zu open, %zu non-manifold edges)", m["open_edges"].get<std::size_t>(),
                  m["nonmanifold_edges"].get<std::size_t>());
    if (m["misoriented_edges"].get<std::size_t>())
      std::printf(", %zu misoriented edges", m["misoriented_edges"].get<std::size_t>());
    if (m["degenerate_triangles"].get<std::size_t>())
      std::printf(", %zu degenerate triangles removed",
                  m["degenerate_triangles"].get<std::size_t>());
    std::printf("  [%s]\n", m["source"].get<std::string>().c_str());
    const auto& r = m["repair"];
    if (r["changed"].get<bool>())
      std::printf("          repaired in %.3f s (before: %zu open, %zu non-manifold, %zu misoriented "
                  "edges; %zu opposite-winding twins removed): %s\n",
                  r["seconds"].get<double>(), r["open_edges_before"].get<std::size_t>(),
                  r["nonmanifold_edges_before"].get<std::size_t>(),
                  r["misoriented_edges_before"].get<std::size_t>(),
                  m["twin_triangles"].get<std::size_t>(), r["summary"].get<std::string>().c_str());
  }
  const auto& n = j["normalization"];
  std::printf(
      "normalize scale %.6g (1 normalized unit = %.6g input units), centre (%.4g %.4g %.4g)\n",
      n["scale"].get<double>(), 1.0 / n["scale"].get<double>(), n["center"][0].get<double>(),
      n["center"][1].get<double>(), n["center"][2].get<double>());
  for (const char* part : {"static", "moving"}) {
    if (!j["sdf"].contains(part)) continue;
    const auto& s = j["sdf"][part];
    std::printf(
        "sdf %-6s %dx%dx%d, spacing %.4g, %.0f MB, %s %.2f s (band %.2f, sign %.2f, far %.2f), "
        "far-field error <= %.3g, L = %.3f, sign by %s\n",
        part, s["dims"][0].get<int>(), s["dims"][1].get<int>(), s["dims"][2].get<int>(),
        s["spacing"].get<double>(), s["memory_mb"].get<double>(),
        s["cache_hit"].get<bool>() ? "cache hit" : "built", s["seconds"].get<double>(),
        s["band_seconds"].get<double>(), s["sign_seconds"].get<double>(),
        s["far_seconds"].get<double>(), s["far_error_bound"].get<double>(),
        s["lipschitz"].get<double>(), s["sign"].get<std::string>().c_str());
  }
  std::printf(
      "samples   %d per part (seed %llu) + feature points: moving %zu, static %zu, %.3f s\n",
      j["config"]["samples"].get<int>(),
      static_cast<unsigned long long>(j["config"]["sample_seed"].get<std::uint64_t>()),
      j["feature_samples"]["moving"].get<std::size_t>(),
      j["feature_samples"]["static"].get<std::size_t>(), j["sampling_seconds"].get<double>());
  for (const char* which : {"start", "goal"}) {
    const auto& c = j[which];
    std::printf("%-9s F = %+.5f (input units %+.5g)", which, c["clearance"].get<double>(),
                c["clearance_input_units"].get<double>());
    if (!c["reverse_clearance"].is_null())
      std::printf(", reverse %+.5f", c["reverse_clearance"].get<double>());
    std::printf(", %zu contacts, %s\n", c["contacts"].get<std::size_t>(),
                c["valid"].get<bool>() ? "valid" : "IN COLLISION");
  }
}

int run_inspect(const InspectOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  Problem problem = load_problem(o.problem_file);
  const double load_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const SetupConfig config = resolve(o.setup);
  PreparedProblem p = prepare_problem(std::move(problem), config);

  const auto& norm = p.normalized.normalization;
  json j;
  j["problem"] = {{"name", p.problem.name},
                  {"file", p.problem.source_file.string()},
                  {"category", p.problem.category},
                  {"units", p.problem.units},
                  {"puzzle", p.problem.puzzle}};
  j["problem"].update(problem_file_json(p.problem, p.normalized));
  j["meshes"] = {{"static", mesh_json(p.problem.static_report)},
                 {"moving", mesh_json(p.problem.moving_report)}};
  j["meshes"]["static"]["repair"]["summary"] = repair_summary(p.problem.static_report);
  j["meshes"]["moving"]["repair"]["summary"] = repair_summary(p.problem.moving_report);
  j["load_seconds"] = load_seconds;
  j["normalization"] = {
      {"scale", norm.scale},
      {"center", {norm.center.x(), norm.center.y(), norm.center.z()}},
      {"moving_offset", {norm.moving_offset.x(), norm.moving_offset.y(), norm.moving_offset.z()}}};
  j["sdf"]["static"] = sdf_json(*p.static_sdf, p.static_sdf_stats);
  if (p.moving_sdf) j["sdf"]["moving"] = sdf_json(*p.moving_sdf, p.moving_sdf_stats);
  j["sampling_seconds"] = p.sampling_seconds;
  j["feature_samples"] = {{"moving", p.moving_feature_samples},
                          {"static", p.static_feature_samples}};
  j["config"] = to_json(config);
  j["start"] = clearance_json(p, p.normalized.start);
  j["goal"] = clearance_json(p, p.normalized.goal);

  if (o.json_output)
    std::cout << j.dump(2) << "\n";
  else
    print_human(j);
  const bool ok = j["start"]["valid"].get<bool>() && j["goal"]["valid"].get<bool>();
  if (!ok)
    std::cerr << "warning: start or goal is in collision beyond delta = " << config.oracle.delta
              << "\n";
  return ok ? kOk : kFailed;
}

}  // namespace

Runner register_inspect(CLI::App& root) {
  auto opts = std::make_shared<InspectOptions>();
  CLI::App* sub = root.add_subcommand(
      "inspect",
      "Load a problem; report meshes, normalization, SDF build and start/goal clearance");
  sub->add_option("problem", opts->problem_file,
                  "instance.json, scene file or OMPL.app problem file (.cfg)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_flag("--json", opts->json_output, "print the report as JSON on stdout");
  add_setup_options(*sub, opts->setup);
  return [opts]() { return run_inspect(*opts); };
}

}  // namespace cmg::app
