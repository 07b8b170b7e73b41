// `cmg replay`: prove a path. Reads the path and its JSON sidecar (problem file, set-up), checks
// every pose with the SDF oracle, MuJoCo (convex pieces) and FCL (original meshes), optionally
// drags the part along it in a dynamic MuJoCo run, and reports. Exit 0 pass, 1 fail, 2 bad input.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/commands.h"
#include "app/help_levels.h"
#include "app/interrupt.h"
#include "app/options.h"
#include "app/replay_options.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "models/problem.h"
#include "planner/pipeline/planner_json.h"
#include "sim/replay.h"
#include "sim/replay_input.h"

namespace cmg::app {
namespace {

using nlohmann::json;

// The dynamic run's options change nothing without --dynamic (the time step and gravity still
// go into the model --mjcf writes), so they are refused rather than ignored.
void check_dynamic_options(const ReplayOptions& o) {
  if (o.config.dynamic) return;
  for (const auto& name : o.given) {
    const bool motion = name == "--speed" || name == "--angular-speed";
    const bool model = name == "--timestep" || name == "--gravity";
    if (motion || (model && o.mjcf_file.empty()))
      throw InputError(name + " sets the dynamic replay: add --dynamic" +
                       (model ? " (or --mjcf to write a model that uses it)" : ""));
  }
}

void check(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

// Every bound is in normalized units (the assembled pair has radius 1). Loose values are refused
// because they would turn the proof off silently: --tolerance or --near inf made every checker
// agree, --goal-tolerance 1e308 accepted a path ending anywhere, --max-step inf checked the file's
// poses only (0 says that on purpose), and NaN passed every comparison.
void validate(const sim::ReplayConfig& c) {
  auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  check(in(c.max_step, 0, 1) && in(c.max_rotation, 0, M_PI),
        "--max-step must be in [0, 1] and --max-rotation in [0, pi] (0: the file's poses)");
  check(c.tolerance > 0 && c.near > 0 && c.tolerance <= 1 && c.near <= 1,
        "--tolerance and --near must be in (0, 1]");
  // Below the hull's own rounding (3.7e-13 on ring_on_rod's exactly convex rod) every patch
  // split to single triangles: --bulge 1e-20 ran past 120 s; 1e-12 replayed in 14 s.
  check(c.decomposition.max_bulge >= 1e-6 && c.decomposition.max_bulge < 0.1,
        "--bulge must be in [1e-6, 0.1) normalized units");
  check(c.decomposition.max_thickness > c.decomposition.min_thickness &&
            c.decomposition.max_thickness <= 1,
        "--shell-thickness must be in (" + std::to_string(c.decomposition.min_thickness) + ", 1]");
  check(c.mjcf.margin > 0 && c.mjcf.margin <= 1, "--margin must be in (0, 1]");
  check(c.mjcf.timestep > 0 && c.mjcf.timestep <= 0.01, "--timestep must be in (0, 0.01]");
  check(c.dynamic_config.speed > 0 && c.dynamic_config.angular_speed > 0 &&
            c.dynamic_config.speed <= 100 && c.dynamic_config.angular_speed <= 100,
        "--speed and --angular-speed must be in (0, 100]");
  // NaN passed every comparison of the goal test (PASS), and NaN gravity hung the dynamic run.
  check(c.dynamic_config.goal_tolerance > 0 && c.dynamic_config.goal_tolerance <= 1,
        "--goal-tolerance must be in (0, 1]");
  check(std::abs(c.mjcf.gravity) <= 1e3, "--gravity must be a number in [-1000, 1000]");
  check(c.threads >= 0 && c.threads <= 1024, "--threads must be in [0, 1024] (0 = all cores)");
  check(c.point_depth.area_samples >= 0 && c.point_depth.area_samples <= 10000000,
        "--point-samples must be in [0, 10000000]");
  check(c.point_check_below >= 0 && c.point_check_below <= 1,
        "--point-check-below must be in [0, 1]");
  check(c.point_refine_steps >= 0 && c.point_refine_steps <= 1000,
        "--point-refine-steps must be in [0, 1000] (0: off)");
  check(c.point_refine_above >= 0 && c.point_refine_above <= 1,
        "--point-refine-above must be in [0, 1]");
  check(c.certify.resolution >= 1e-6 && c.certify.resolution <= 0.1,
        "--certify-resolution must be in [1e-6, 0.1] (normalized)");
}

int run_replay(ReplayOptions o) {
  auto& c = o.config;
  validate(c);
  check_dynamic_options(o);
  cmg::validate(o.exact);
  sim::ReplayInputOptions ro;
  ro.problem_file = o.problem_file;
  ro.sdf_resolution = o.sdf_resolution;
  ro.threads = c.threads;
  ro.no_cache = o.no_cache;
  ro.cache_dir = o.cache_dir;
  ro.strict = o.strict;
  ro.no_strict = o.no_strict;
  ro.goal_test = o.goal_test;
  // Ctrl-C once the problem is loaded: stop the grid builds and the checks, still write the
  // report (while the meshes load it ends the process, as before any long stage).
  std::optional<InterruptScope> interrupt;
  ro.loaded = [&interrupt](const Problem& problem) {
    check_closed_meshes(problem);
    interrupt.emplace();
  };
  sim::ReplayInput in = sim::read_replay_input(o.path_file, ro, InterruptScope::flag());
  const json& sidecar = in.sidecar;
  const std::filesystem::path& problem_file = in.problem_file;
  const PathFrame& frame = in.frame;
  const Path& path = in.path;
  const SetupConfig& setup = in.setup;
  const PreparedProblem& prepared = *in.prepared;
  c.cache_dir = setup.cache_dir;
  c.mjcf_file = o.mjcf_file;
  c.narrowphase = o.narrowphase == "mpr" ? sim::Narrowphase::kMpr : sim::Narrowphase::kEpa;
  c.goal_test = in.goal_test;
  c.strict = in.strict;
  if (!prepared.interrupted)
    std::fprintf(stderr,
                 "replay: checking %s (%zu path poses, densified) with SDF, MuJoCo and FCL\n",
                 o.path_file.c_str(), path.poses.size());
  sim::ReplayReport report = sim::replay_path(prepared, path, c, InterruptScope::flag());
  const bool interrupted = report.verdict == "interrupted";
  if (sidecar.contains("normalization") && sidecar["normalization"].contains("scale")) {
    const double planned = sidecar["normalization"].value("scale", 0.0);
    if (std::abs(planned - report.scale) > 1e-9 * report.scale)
      report.warnings.push_back("the problem's normalization changed since planning (scale " +
                                std::to_string(planned) + " -> " + std::to_string(report.scale) +
                                ")");
  }
  json j = sim::to_json(report);
  // Not part of the verdict (that is the checkers' with their allowances): the exact depth of the
  // path's own poses, next to them (docs/oracle.md, "Grid error against exact depth").
  json exact = nullptr;
  if (o.exact.area_samples > 0 && !interrupted) {
    const Normalization& norm = prepared.normalized.normalization;
    std::vector<Pose> normalized;
    for (const Pose& pose : path.poses) normalized.push_back(norm.to_normalized(pose));
    exact = to_json(exact_path_check(prepared, normalized, o.exact, c.threads), o.exact,
                    prepared.oracle->config().delta, norm.scale);
  }
  j["exact_check"] = exact;
  j["path_file"] = std::filesystem::absolute(o.path_file).string();
  j["problem_file"] = std::filesystem::absolute(problem_file).string();
  j.update(frame.to_json());
  j["setup"] = to_json(setup);
  j["replay_config"] = {{"max_step", c.max_step},
                        {"max_rotation", c.max_rotation},
                        {"tolerance", c.tolerance},
                        {"near", c.near},
                        {"dynamic", c.dynamic},
                        {"margin", c.mjcf.margin},
                        {"point_samples", c.point_depth.area_samples},
                        {"point_check_below", c.point_check_below},
                        {"point_refine_steps", c.point_refine_steps},
                        {"point_refine_above", c.point_refine_above},
                        {"goal_test", c.goal_test},
                        {"strict", c.strict},
                        {"certify_resolution", c.certify.resolution},
                        {"decomposition", json(c.decomposition)}};
  for (const char* key : {"planner", "seed", "solved"})
    if (sidecar.contains(key)) j["sidecar"][key] = sidecar[key];
  if (!o.report_file.empty()) write_file_atomic(o.report_file, j.dump(2) + "\n");
  if (o.json_output)
    std::cout << j.dump(2) << "\n";
  else {
    std::cout << sim::summary(report);
    if (!exact.is_null())
      std::printf(
          "  exact point depth (path poses with F < -%.2g delta): max %.4g normalized over %zu "
          "poses, %s delta\n",
          o.exact.check_below, exact["max_penetration_normalized"].get<double>(),
          exact["poses_checked"].get<std::size_t>(),
          exact["within_delta"].get<bool>() ? "within" : "BEYOND");
  }
  if (interrupted) return kInterrupted;
  return report.verdict == "pass" ? kOk : kFailed;
}

}  // namespace

Runner register_replay(CLI::App& root) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* sub = root.add_subcommand(
      "replay",
      "Prove a path: check every pose with the SDF oracle, MuJoCo and FCL (and optionally a "
      "dynamic MuJoCo run); exit 0 when it passes, 1 when it fails, 2 for bad input");
  add_replay_options(*sub, *o);
  add_help_levels(*sub, replay_everyday_options());
  return [o, sub]() {
    o->given = given_options(*sub);
    return run_replay(*o);
  };
}

}  // namespace cmg::app
