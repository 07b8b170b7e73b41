// `cmg replay`: prove a path. Reads the path and its JSON sidecar (problem file, set-up), checks
// every pose with the SDF oracle, MuJoCo (convex pieces) and FCL (original meshes), optionally
// drags the part along it in a dynamic MuJoCo run, and reports. Exit 0 pass, 1 fail, 2 bad input.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/options.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "models/problem.h"
#include "planner/planner_json.h"
#include "sim/replay.h"
#include "sim/replay_input.h"

namespace cmg::app {
namespace {

using nlohmann::json;

struct ReplayOptions {
  std::string path_file;
  std::string problem_file;  ///< overrides the sidecar's; the sidecar is then optional
  std::string report_file;
  std::string mjcf_file;
  std::string cache_dir;
  bool no_cache = false;
  bool json_output = false;
  int sdf_resolution = 0;
  std::string narrowphase = "epa";
  std::string goal_test;  ///< given: overrides the sidecar's parameters.goal_test
  bool strict = false, no_strict = false;  ///< given: override the sidecar's parameters.strict
  sim::ReplayConfig config;
  ExactPathConfig exact;           ///< exact point depth at the path's deep poses
  std::vector<std::string> given;  ///< options given on the command line
};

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
  auto& c = o->config;
  CLI::App* sub = root.add_subcommand(
      "replay",
      "Prove a path: check every pose with the SDF oracle, MuJoCo and FCL (and optionally a "
      "dynamic MuJoCo run); exit 0 when it passes, 1 when it fails, 2 for bad input");
  sub->add_option("path", o->path_file,
                  "path file (its sidecar <path>.json names the problem, or give --problem)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--problem", o->problem_file,
                  "problem file (instance.json, scene or OMPL.app .cfg) instead of the sidecar's; "
                  "the sidecar is then optional")
      ->check(CLI::ExistingFile);
  sub->add_option("--goal-test", o->goal_test,
                  "how the path's end is judged: pose (reach the problem's goal pose), "
                  "disassembled, or none (judge the motion only; start and end against the "
                  "problem's are warnings); default: the sidecar's, pose when it has none, none "
                  "for a path file without a sidecar");
  sub->add_flag("--dynamic", c.dynamic,
                "also drag the part along the path through a weld in a dynamic MuJoCo run");
  sub->add_option("--report", o->report_file, "write the JSON report to this file");
  sub->add_flag("--json", o->json_output, "print the JSON report instead of the summary");
  sub->add_option("--mjcf", o->mjcf_file, "write the MuJoCo model (MJCF) to this file");
  sub->add_option("--max-step", c.max_step,
                  "densify: translation between checked poses, normalized units (0: as given)")
      ->capture_default_str();
  sub->add_option("--max-rotation", c.max_rotation, "densify: rotation between checked poses (rad)")
      ->capture_default_str();
  sub->add_option("--tolerance", c.tolerance,
                  "two checkers disagree when they differ by more than this (normalized)")
      ->capture_default_str();
  sub->add_option("--near", c.near, "values above this are 'clear' and compare equal")
      ->capture_default_str();
  sub->add_option("--point-samples", c.point_depth.area_samples,
                  "area samples per part (plus every vertex) whose exact depth on the meshes is "
                  "measured at every pose some checker reads deeper than --point-check-below x "
                  "delta: a pose beyond delta fails the path, and a piece depth beyond delta + "
                  "bulge fails it only if its pose does (0: off; piece depths then fail it alone)")
      ->capture_default_str();
  sub->add_option("--point-check-below", c.point_check_below,
                  "fraction of delta: poses where the SDF, FCL or MuJoCo read deeper than this get "
                  "the exact point depth")
      ->capture_default_str();
  sub->add_option("--point-refine-steps", c.point_refine_steps,
                  "the motions next to a pose whose exact point depth is deeper than "
                  "--point-refine-above x delta are measured again at this many - 1 evenly spaced "
                  "interpolants (a path's deepest point can lie between the checked poses); "
                  "0 or 1: off")
      ->capture_default_str();
  sub->add_option("--point-refine-above", c.point_refine_above,
                  "fraction of delta: the exact point depth that gets the motions next to a pose "
                  "measured between poses")
      ->capture_default_str();
  sub->add_flag("--strict", o->strict,
                "strict: also fail any pose or motion where FCL finds the parts touching "
                "(planner/path_certifier.h; default: the sidecar's parameters.strict)");
  sub->add_flag("--no-strict", o->no_strict, "not strict, even for a strict plan's path");
  sub->add_option("--certify-resolution", c.certify.resolution,
                  "strict: the certificate's discrete step where distances are tiny (normalized)")
      ->capture_default_str();
  sub->add_option("--bulge", c.decomposition.max_bulge,
                  "convex pieces may stick out this far beyond the surface (normalized), in "
                  "[1e-6, 0.1)")
      ->capture_default_str()
      ->group("Decomposition");
  sub->add_option("--shell-thickness", c.decomposition.max_thickness,
                  "inward thickness of the convex pieces (normalized)")
      ->capture_default_str()
      ->group("Decomposition");
  sub->add_option("--margin", c.mjcf.margin, "MuJoCo reports contacts closer than this")
      ->capture_default_str()
      ->group("MuJoCo");
  sub->add_option("--mujoco-narrowphase", o->narrowphase,
                  "MuJoCo mesh-mesh collision: epa (GJK+EPA) or mpr (MuJoCo's own, inexact depth)")
      ->capture_default_str()
      ->check(CLI::IsMember({"epa", "mpr"}))
      ->group("MuJoCo");
  sub->add_option("--timestep", c.mjcf.timestep, "dynamic replay time step (s)")
      ->capture_default_str()
      ->group("MuJoCo");
  sub->add_option("--speed", c.dynamic_config.speed, "dynamic: target speed (normalized units/s)")
      ->capture_default_str()
      ->group("MuJoCo");
  sub->add_option("--angular-speed", c.dynamic_config.angular_speed,
                  "dynamic: target rotation speed (rad/s)")
      ->capture_default_str()
      ->group("MuJoCo");
  sub->add_option("--gravity", c.mjcf.gravity, "dynamic: gravity along -z (normalized units/s^2)")
      ->capture_default_str()
      ->group("MuJoCo");
  sub->add_option("--goal-tolerance", c.dynamic_config.goal_tolerance,
                  "the path and the dynamic run must end this close to the goal (normalized)")
      ->capture_default_str();
  sub->add_option("--sdf-resolution", o->sdf_resolution,
                  "SDF grid resolution (0: the sidecar's set-up)")
      ->capture_default_str();
  sub->add_option("--threads", c.threads,
                  "worker threads (0 = all cores, or $OMP_NUM_THREADS when set)")
      ->capture_default_str();
  add_exact_check_options(*sub, o->exact);
  sub->add_option("--cache-dir", o->cache_dir,
                  "SDF and convex-piece cache (default $CMG_CACHE_DIR, $XDG_CACHE_HOME/cmg or "
                  "~/.cache/cmg)");
  sub->add_flag("--no-cache", o->no_cache, "always rebuild SDF grids and convex pieces");
  return [o, sub]() {
    o->given = given_options(*sub);
    return run_replay(*o);
  };
}

}  // namespace cmg::app
