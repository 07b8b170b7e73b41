// `cmg replay`'s option table.
#include "app/replay_options.h"

#include "app/options.h"

namespace cmg::app {

void add_replay_options(CLI::App& app, ReplayOptions& o) {
  auto& c = o.config;
  app.add_option("path", o.path_file,
                 "path file (its sidecar <path>.json names the problem, or give --problem)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--problem", o.problem_file,
                 "problem file (instance.json, scene or OMPL.app .cfg) instead of the sidecar's; "
                 "the sidecar is then optional")
      ->check(CLI::ExistingFile);
  app.add_option("--goal-test", o.goal_test,
                 "how the path's end is judged: pose (reach the problem's goal pose), "
                 "disassembled, or none (judge the motion only; start and end against the "
                 "problem's are warnings); default: the sidecar's, pose when it has none, none "
                 "for a path file without a sidecar");
  app.add_flag("--dynamic", c.dynamic,
               "also drag the part along the path through a weld in a dynamic MuJoCo run");
  app.add_option("--report", o.report_file, "write the JSON report to this file");
  app.add_flag("--json", o.json_output, "print the JSON report instead of the summary");
  app.add_option("--mjcf", o.mjcf_file, "write the MuJoCo model (MJCF) to this file");
  app.add_option("--max-step", c.max_step,
                 "densify: translation between checked poses, normalized units (0: as given)")
      ->capture_default_str();
  app.add_option("--max-rotation", c.max_rotation, "densify: rotation between checked poses (rad)")
      ->capture_default_str();
  app.add_option("--tolerance", c.tolerance,
                 "two checkers disagree when they differ by more than this (normalized)")
      ->capture_default_str();
  app.add_option("--near", c.near, "values above this are 'clear' and compare equal")
      ->capture_default_str();
  app.add_option("--point-samples", c.point_depth.area_samples,
                 "area samples per part (plus every vertex) whose exact depth on the meshes is "
                 "measured at every pose some checker reads deeper than --point-check-below x "
                 "delta: a pose beyond delta fails the path, and a piece depth beyond delta + "
                 "bulge fails it only if its pose does (0: off; piece depths then fail it alone)")
      ->capture_default_str();
  app.add_option("--point-check-below", c.point_check_below,
                 "fraction of delta: poses where the SDF, FCL or MuJoCo read deeper than this get "
                 "the exact point depth")
      ->capture_default_str();
  app.add_option("--point-refine-steps", c.point_refine_steps,
                 "the motions next to a pose whose exact point depth is deeper than "
                 "--point-refine-above x delta are measured again at this many - 1 evenly spaced "
                 "interpolants (a path's deepest point can lie between the checked poses); "
                 "0 or 1: off")
      ->capture_default_str();
  app.add_option("--point-refine-above", c.point_refine_above,
                 "fraction of delta: the exact point depth that gets the motions next to a pose "
                 "measured between poses")
      ->capture_default_str();
  app.add_flag("--strict", o.strict,
               "strict: also fail any pose or motion where FCL finds the parts touching "
               "(planner/postprocess/path_certifier.h; default: the sidecar's parameters.strict)");
  app.add_flag("--no-strict", o.no_strict, "not strict, even for a strict plan's path");
  app.add_option("--certify-resolution", c.certify.resolution,
                 "strict: the certificate's discrete step where distances are tiny (normalized)")
      ->capture_default_str();
  app.add_option("--bulge", c.decomposition.max_bulge,
                 "convex pieces may stick out this far beyond the surface (normalized), in "
                 "[1e-6, 0.1)")
      ->capture_default_str()
      ->group("Decomposition");
  app.add_option("--shell-thickness", c.decomposition.max_thickness,
                 "inward thickness of the convex pieces (normalized)")
      ->capture_default_str()
      ->group("Decomposition");
  app.add_option("--margin", c.mjcf.margin, "MuJoCo reports contacts closer than this")
      ->capture_default_str()
      ->group("MuJoCo");
  app.add_option("--mujoco-narrowphase", o.narrowphase,
                 "MuJoCo mesh-mesh collision: epa (GJK+EPA) or mpr (MuJoCo's own, inexact depth)")
      ->capture_default_str()
      ->check(CLI::IsMember({"epa", "mpr"}))
      ->group("MuJoCo");
  app.add_option("--timestep", c.mjcf.timestep, "dynamic replay time step (s)")
      ->capture_default_str()
      ->group("MuJoCo");
  app.add_option("--speed", c.dynamic_config.speed, "dynamic: target speed (normalized units/s)")
      ->capture_default_str()
      ->group("MuJoCo");
  app.add_option("--angular-speed", c.dynamic_config.angular_speed,
                 "dynamic: target rotation speed (rad/s)")
      ->capture_default_str()
      ->group("MuJoCo");
  app.add_option("--gravity", c.mjcf.gravity, "dynamic: gravity along -z (normalized units/s^2)")
      ->capture_default_str()
      ->group("MuJoCo");
  app.add_option("--goal-tolerance", c.dynamic_config.goal_tolerance,
                 "the path and the dynamic run must end this close to the goal (normalized)")
      ->capture_default_str();
  app.add_option("--sdf-resolution", o.sdf_resolution,
                 "SDF grid resolution (0: the sidecar's set-up)")
      ->capture_default_str();
  app.add_option("--threads", c.threads,
                 "worker threads (0 = all cores, or $OMP_NUM_THREADS when set)")
      ->capture_default_str();
  add_exact_check_options(app, o.exact);
  app.add_option("--cache-dir", o.cache_dir,
                 "SDF and convex-piece cache (default $CMG_CACHE_DIR, $XDG_CACHE_HOME/cmg or "
                 "~/.cache/cmg)");
  app.add_flag("--no-cache", o.no_cache, "always rebuild SDF grids and convex pieces");
}

const std::vector<std::string>& replay_everyday_options() {
  static const std::vector<std::string> names = {
      "--problem", "--goal-test", "--strict", "--dynamic", "--report", "--json", "--threads"};
  return names;
}

}  // namespace cmg::app
