// `cmg plan`: plan a disassembly path, post-process it, re-validate it densely, write the path
// and its JSON report (also on failure or Ctrl-C).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/options.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "planner/exact_depth.h"
#include "planner/exact_repair.h"
#include "planner/path_tools.h"
#include "planner/planner_json.h"
#include "planner/problem_setup.h"
#include "planner/rrt_planner.h"
#ifdef CMG_HAVE_OMPL
#include "planner/ompl_baselines.h"
#endif
#ifdef CMG_HAVE_SIM
#include "sim/replay.h"
#endif
#ifdef CMG_HAVE_RENDER
#include "render/render.h"
#endif

namespace cmg::app {
namespace {

using nlohmann::json;

std::atomic<bool> g_interrupt{false};
extern "C" void on_sigint(int) {
  g_interrupt = true;
}

struct PlanOptions {
  std::string problem_file;
  std::string out_dir;
  SetupOptions setup;
  PlannerConfig planner;
  bool no_tangent_cone = false;
  std::string retraction = "gauss-newton-adam";
  std::string clustering = "greedy";
  int shortcut_attempts = 300;
  double output_resolution = 0.01;
  double validation_resolution = 0.001;
  ExactPathConfig exact;           ///< exact point depth of the written path's deep poses
  ExactRepairConfig repair;        ///< moves poses the exact depth puts beyond target x delta
  int exact_retries = 2;           ///< new searches when the exact check puts the path beyond delta
  std::string workspace = "auto";  ///< "auto" (auto_workspace) or a half-width, normalized
  bool quiet = false;
  bool verify = false;  ///< replay in MuJoCo + FCL cross-check after planning
  bool render = false;  ///< write a frame strip after planning
  bool tree = false;    ///< write the explored tree (<name>.tree)
};

json normalization_json(const Normalization& n) {
  return {{"scale", n.scale},
          {"center", {n.center.x(), n.center.y(), n.center.z()}},
          {"moving_offset", {n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z()}}};
}

// One search's post-processed path and its checks (cmg plan's report keys).
struct Processed {
  bool solved = false;       ///< the dense re-validation passed
  bool exact_within = true;  ///< the exact check is within delta (or off)
  double exact_depth = 0.0;  ///< the exact check's deepest point, normalized
  double max_penetration = 0.0;
  double seconds = 0.0;  ///< post-processing and checks
  json path_json = nullptr, reval_json = nullptr, exact_json = nullptr, repair_json = nullptr;
  Path path;
  std::string message;
};

json attempt_json(std::uint64_t seed, const PlanResult& r, const Processed& p) {
  return {{"seed", seed},
          {"status", to_string(r.status)},
          {"search_s", r.stats.refine_seconds + r.stats.search_seconds},
          {"postprocess_s", p.seconds},
          {"iterations", r.stats.iterations},
          {"solved", p.solved},
          {"exact_within_delta", p.exact_json.is_null() ? json(nullptr) : json(p.exact_within)},
          {"exact_max_penetration_normalized",
           p.exact_json.is_null() ? json(nullptr) : json(p.exact_depth)}};
}

int run_plan(PlanOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto since = [](clock::time_point t) {
    return std::chrono::duration<double>(clock::now() - t).count();
  };
  PlannerConfig pc = o.planner;
  const bool auto_ws = o.workspace == "auto";
  if (!auto_ws) {
    // The whole string must be a number (std::stod alone accepts "2x").
    std::size_t used = 0;
    try {
      pc.workspace = std::stod(o.workspace, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != o.workspace.size() || !(pc.workspace > 0) || !std::isfinite(pc.workspace))
      throw InputError("--workspace must be auto or a positive number, got \"" + o.workspace +
                       "\"");
  }
  pc.keep_tree = o.tree;
  pc.threads = o.setup.config.sdf.threads;
  if (o.no_tangent_cone) pc.extend.tangent_cone = false;
  pc.extend.retraction = parse_retraction(o.retraction);
  pc.extend.clustering = parse_contact_clustering(o.clustering);
#ifdef CMG_HAVE_OMPL
  const bool use_ompl = is_ompl_planner(pc.planner);
#else
  const bool use_ompl = false;
#endif
  if (!use_ompl) validate(pc);
  if (use_ompl && pc.goal_test != "pose")
    throw InputError("--goal-test " + pc.goal_test +
                     ": the OMPL baselines plan to the goal pose only (--goal-test pose)");
  if (!(o.output_resolution > 0) || !(o.validation_resolution > 0))
    throw InputError("--output-resolution and --validation-resolution must be positive");
  validate(o.exact);
  if (!(o.repair.target >= 0 && o.repair.target <= 1))
    throw InputError("--exact-repair must be 0 (off) or in (0, 1], got " +
                     std::to_string(o.repair.target));
  if (!(o.repair.max_move >= 0) || !std::isfinite(o.repair.max_move))
    throw InputError("--repair-max-move must be >= 0 (0 = no limit), got " +
                     std::to_string(o.repair.max_move));
  if (!(o.repair.edge_limit > 0 && o.repair.edge_limit <= 1))
    throw InputError("--repair-edge-limit must be in (0, 1], got " +
                     std::to_string(o.repair.edge_limit));
  if (o.exact_retries < 0)
    throw InputError("--exact-retries must be >= 0, got " + std::to_string(o.exact_retries));
  const SetupConfig setup = resolve(o.setup);

  Problem problem = load_problem(o.problem_file);
  const double load_s = since(t0);
  const std::string stem = problem.name.empty() ? "path" : problem.name;
  const std::filesystem::path out_dir =
      o.out_dir.empty() ? std::filesystem::path("out") /
                              (stem + "-" + pc.planner + "-s" + std::to_string(pc.seed))
                        : std::filesystem::path(o.out_dir);
  const std::filesystem::path path_file = std::filesystem::absolute(out_dir / (stem + ".path"));
  const std::filesystem::path report_file = sidecar_file(path_file);

  const auto t_setup = clock::now();
  PreparedProblem p = prepare_problem(std::move(problem), setup);
  const double setup_s = since(t_setup);
  const Normalization& norm = p.normalized.normalization;
  const Config start = pose_to_config(p.normalized.start);
  const Config goal = pose_to_config(p.normalized.goal);
  if (auto_ws) pc.workspace = auto_workspace(start, goal);

  json report;
  report["format"] = "cmg-path-1";
  report["planner"] = pc.planner;
  report["seed"] = pc.seed;
  report["problem_file"] = std::filesystem::absolute(o.problem_file).string();
  report["problem"] = {{"name", p.problem.name},
                       {"category", p.problem.category},
                       {"units", p.problem.units},
                       {"puzzle", p.problem.puzzle}};
  report["setup"] = to_json(setup);
  report["parameters"] = to_json(pc);
  report["parameters"]["shortcut_attempts"] = o.shortcut_attempts;
  report["parameters"]["output_resolution"] = o.output_resolution;
  report["parameters"]["validation_resolution"] = o.validation_resolution;
  report["parameters"]["exact_samples"] = o.exact.area_samples;
  report["parameters"]["exact_below"] = o.exact.check_below;
  report["parameters"]["exact_repair"] = o.repair.target;
  report["parameters"]["repair_max_move"] = o.repair.max_move;
  report["parameters"]["repair_edge_limit"] = o.repair.edge_limit;
  report["parameters"]["exact_retries"] = o.exact_retries;
  report["parameters"]["workspace_rule"] = auto_ws ? "auto" : "given";
  report["normalization"] = normalization_json(norm);
  report["start_clearance"] =
      p.oracle->combined_clearance(p.normalized.start.isometry()) / norm.scale;
  report["goal_clearance"] =
      p.oracle->combined_clearance(p.normalized.goal.isometry()) / norm.scale;
  write_file_atomic(
      out_dir / "config.json",
      json{{"setup", report["setup"]}, {"parameters", report["parameters"]}}.dump(2) + "\n");

  std::signal(SIGINT, on_sigint);
  std::signal(SIGTERM, on_sigint);
  const bool tty = isatty(STDERR_FILENO);
  double last_line = -100;  // elapsed time of the last progress line (each search restarts it)
  auto progress = [&](const PlanProgress& pr) {
    if (o.quiet) return;
    if (!tty && pr.elapsed - last_line < 10) return;
    last_line = pr.elapsed;
    const PlanStats& s = *pr.stats;
    char lazy[96] = "";
    if (pc.lazy_edges)
      std::snprintf(lazy, sizeof lazy, "  lazy: %llu repaired, %llu cut (%llu nodes)",
                    static_cast<unsigned long long>(s.lazy_repaired),
                    static_cast<unsigned long long>(s.lazy_failures),
                    static_cast<unsigned long long>(s.dead_nodes));
    std::fprintf(stderr,
                 "%s[%7.1fs] iter %llu  nodes %llu  boxes %zu (level %d)  closest to goal %.4f%s%s",
                 tty ? "\r" : "", pr.elapsed, static_cast<unsigned long long>(s.iterations),
                 static_cast<unsigned long long>(s.nodes), s.boxes, s.refine_level,
                 s.best_goal_distance, lazy, tty ? "   " : "\n");
    std::fflush(stderr);
  };
  std::unique_ptr<DisassemblyTest> disassembly;
  if (pc.goal_test == "disassembled")
    disassembly =
        std::make_unique<DisassemblyTest>(p.normalized.static_part, p.normalized.moving_part);
  auto search = [&](const PlannerConfig& c) {
#ifdef CMG_HAVE_OMPL
    if (use_ompl) return plan_ompl(*p.oracle, start, goal, c, &g_interrupt);
#endif
    return plan_rrt(*p.oracle, start, goal, c, &g_interrupt, progress, disassembly.get());
  };
  StateValidity sv(*p.oracle);
  // Post-processing and the independent dense re-validation of one search's path.
  auto process = [&](const PlanResult& r, std::uint64_t seed) {
    const auto t_post = clock::now();
    Processed out;
    std::vector<Config> path = r.path;
    const std::size_t raw = path.size();
    const int shortcuts = shortcut(path, sv, o.shortcut_attempts, seed ^ 0xabcdefULL);
    path = densify_chart(path, sv, o.output_resolution);
    double deepest_interpolant = INFINITY;  // the repair's last edge scans (normalized)
    if (o.repair.target > 0 && o.exact.area_samples > 0) {
      ExactRepairConfig rc = o.repair;
      rc.measure = o.exact;
      rc.max_edge = o.output_resolution;
      const ExactRepairStats rs = repair_exact_depth(p, sv, path, rc, pc.threads);
      deepest_interpolant = rs.deepest_interpolant;
      out.repair_json = to_json(rs, rc, norm.scale);
    }
    std::vector<Pose> normalized;
    for (const auto& q : path) normalized.push_back(config_to_pose(q));
    normalized.front() = p.normalized.start;
    if (!disassembly) normalized.back() = p.normalized.goal;
    const Revalidation rv = revalidate(normalized, *p.oracle, o.validation_resolution);
    out.max_penetration = std::max(0.0, -rv.min_clearance) / norm.scale;
    out.reval_json = {{"valid", rv.valid},
                      {"min_clearance", rv.min_clearance / norm.scale},
                      {"min_clearance_normalized", rv.min_clearance},
                      {"worst_pose", rv.worst_pose},
                      {"checks", rv.checks},
                      {"resolution_normalized", rv.resolution}};
    if (o.exact.area_samples > 0) {
      const ExactPathCheck ec = exact_path_check(p, normalized, o.exact, pc.threads);
      // A point between two poses that the repair's edge scan measured beyond delta makes the
      // path beyond delta too (replay interpolates between the poses and would fail it).
      const double delta = p.oracle->config().delta;
      const bool between = deepest_interpolant < -delta;
      out.exact_within = (ec.poses_checked == 0 || ec.min_depth > -delta) && !between;
      out.exact_depth = std::max(ec.poses_checked > 0 ? -ec.min_depth : 0.0,
                                 between ? -deepest_interpolant : 0.0);
      out.exact_json = to_json(ec, o.exact, delta, norm.scale);
      out.exact_json["within_delta"] = out.exact_within;
      out.exact_json["interpolant_beyond_delta"] = between;
    }
    for (const auto& q : normalized) out.path.poses.push_back(norm.to_world(q));
    double translation = 0;
    for (std::size_t i = 1; i < out.path.poses.size(); ++i)
      translation += (out.path.poses[i].position - out.path.poses[i - 1].position).norm();
    out.path_json = {{"poses", out.path.poses.size()},
                     {"planner_configurations", raw},
                     {"shortcuts", shortcuts},
                     {"length_chart_normalized", chart_length(path)},
                     {"length_translation", translation}};
    out.solved = rv.valid;
    if (!rv.valid)
      out.message = "the path failed dense re-validation (min clearance " +
                    std::to_string(rv.min_clearance) + " normalized)";
    out.seconds = since(t_post);
    return out;
  };

  PlanResult result = search(pc);
  // Refine + search and post-processing over every attempt; the kept path's post-processing is
  // not planning time, the others' is (it decided to search again).
  double refine_s = result.stats.refine_seconds, search_s = result.stats.search_seconds;
  double post_all = 0;
  Processed best;
  json attempts = json::array();
  if (result.status == PlanStatus::kExactSolution) best = process(result, pc.seed);
  post_all += best.seconds;
  attempts.push_back(attempt_json(pc.seed, result, best));
  // A path the exact check puts beyond delta is replaced by a new search's, if one is within it
  // (or shallower), in the time left.
  for (int a = 1; a <= o.exact_retries && best.solved && !best.exact_within && !g_interrupt; ++a) {
    PlannerConfig retry = pc;
    retry.seed = pc.seed + static_cast<std::uint64_t>(a) * 0x9E3779B97F4A7C15ULL;
    retry.time_limit = pc.time_limit - (refine_s + search_s + post_all);
    if (!(retry.time_limit > 0)) break;
    if (!o.quiet)
      std::fprintf(stderr,
                   "exact check: max penetration %.4g, beyond delta (%.4g input units); "
                   "searching again with seed %llu (retry %d of %d, %.1f s left)\n",
                   best.exact_depth / norm.scale, p.oracle->config().delta / norm.scale,
                   static_cast<unsigned long long>(retry.seed), a, o.exact_retries,
                   retry.time_limit);
    last_line = -100;
    PlanResult r = search(retry);
    refine_s += r.stats.refine_seconds;
    search_s += r.stats.search_seconds;
    Processed pr;
    if (r.status == PlanStatus::kExactSolution) pr = process(r, retry.seed);
    post_all += pr.seconds;
    attempts.push_back(attempt_json(retry.seed, r, pr));
    if (pr.solved && (pr.exact_within || pr.exact_depth < best.exact_depth)) {
      best = std::move(pr);
      result = std::move(r);
    }
  }
  const double post_s = best.seconds;
  const double planning_s = refine_s + search_s + (post_all - post_s);
  if (tty && !o.quiet) std::fprintf(stderr, "\n");
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const bool solved = best.solved;
  if (result.status == PlanStatus::kExactSolution) {
    if (!best.message.empty()) result.message = best.message;
    write_path(best.path, path_file);
  }
  if (o.tree && !result.tree.empty()) {
    // One node per line, "parent x y z qx qy qz qw" in input units and frame (docs/formats.md).
    std::string text = "# cmg tree: parent x y z qx qy qz qw (input units; parent -1 = start)\n";
    char line[256];
    for (std::size_t i = 0; i < result.tree.size(); ++i) {
      const Pose w = norm.to_world(config_to_pose(result.tree[i]));
      const Eigen::Quaterniond& r = w.orientation;
      std::snprintf(line, sizeof line, "%d %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n",
                    result.tree_parent[i], w.position.x(), w.position.y(), w.position.z(), r.x(),
                    r.y(), r.z(), r.w());
      text += line;
    }
    write_file_atomic(out_dir / (stem + ".tree"), text);
    report["tree_file"] = std::filesystem::absolute(out_dir / (stem + ".tree")).string();
  }
  report["solved"] = solved;
  report["status"] = to_string(result.status);
  report["status_code"] = static_cast<int>(result.status);
  report["message"] = result.message;
  report["planning_time_s"] = planning_s;
  report["attempts"] = attempts;
  report["path_file"] =
      result.status == PlanStatus::kExactSolution ? json(path_file.string()) : json(nullptr);
  report["max_penetration"] =
      result.status == PlanStatus::kExactSolution ? json(best.max_penetration) : json(nullptr);
  report["path"] = best.path_json;
  report["revalidation"] = best.reval_json;
  report["exact_check"] = best.exact_json;
  report["exact_repair"] = best.repair_json;
  report["times"] = {{"load_s", load_s},
                     {"setup_s", setup_s},
                     {"sdf_s", p.static_sdf_stats.seconds + p.moving_sdf_stats.seconds},
                     {"refine_s", refine_s},
                     {"search_s", search_s},
                     {"postprocess_s", post_s},
                     {"total_s", since(t0)}};
  report["counts"] = to_json(result.stats);
  // Proof and pictures of a solved path (when those libraries are built).
  int verify_code = kOk;
  if (solved && o.verify) {
#ifdef CMG_HAVE_SIM
    sim::ReplayConfig rc;
    rc.cache_dir = setup.cache_dir;
    rc.threads = setup.sdf.threads;
    rc.goal_test = pc.goal_test;
    const sim::ReplayReport rr = sim::replay_path(p, read_path(path_file), rc);
    const auto replay_file = out_dir / (stem + ".replay.json");
    write_file_atomic(replay_file, sim::to_json(rr).dump(2) + "\n");
    report["verification"] = {{"verdict", rr.verdict}, {"report_file", replay_file.string()}};
    std::printf("%s", sim::summary(rr).c_str());
    if (rr.verdict != "pass") verify_code = kFailed;
#else
    throw InputError("--verify needs the sim library (configure with -DCMG_BUILD_SIM=ON)");
#endif
  }
  if (solved && o.render) {
#ifdef CMG_HAVE_RENDER
    const auto strip_file = out_dir / (stem + ".strip.png");
    render_strip(p, read_path(path_file), RenderConfig{}, strip_file);
    report["strip_file"] = strip_file.string();
    std::printf("  strip %s\n", strip_file.string().c_str());
#else
    throw InputError("--render needs the render library (configure with -DCMG_BUILD_RENDER=ON)");
#endif
  }
  write_file_atomic(report_file, report.dump(2) + "\n");

  std::printf("%s: %s after %.2f s (%llu iterations, %llu nodes, %zu boxes)\n", pc.planner.c_str(),
              solved ? "SOLVED" : "not solved", report["planning_time_s"].get<double>(),
              static_cast<unsigned long long>(result.stats.iterations),
              static_cast<unsigned long long>(result.stats.nodes), result.stats.boxes);
  std::printf("  %s\n", result.message.c_str());
  const json& path_json = best.path_json;
  const json& exact_json = best.exact_json;
  if (!path_json.is_null())
    std::printf("  path %s: %zu poses, max penetration %.4g (input units), re-validation %s\n",
                path_file.string().c_str(), path_json["poses"].get<std::size_t>(),
                best.max_penetration, solved ? "passed" : "FAILED");
  if (!exact_json.is_null())
    std::printf(
        "  exact point depth: max penetration %.4g (input units) over %zu deep poses, %s "
        "delta (%.4g input units)\n",
        exact_json["max_penetration"].get<double>(), exact_json["poses_checked"].get<std::size_t>(),
        exact_json["within_delta"].get<bool>() ? "within" : "BEYOND",
        p.oracle->config().delta / norm.scale);
  std::printf("  report %s\n", report_file.string().c_str());
  if (result.status == PlanStatus::kInvalidStart || result.status == PlanStatus::kInvalidGoal) {
    std::cerr << "error: " << result.message << "\n";
    return kInputError;
  }
  if (result.status == PlanStatus::kAbort) return kInterrupted;
  return solved ? verify_code : kFailed;
}

}  // namespace

Runner register_plan(CLI::App& root) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = root.add_subcommand("plan", "Plan a disassembly path (CMG-RRT or a baseline)");
  sub->add_option("problem", o->problem_file, "instance.json or scene file")
      ->required()
      ->check(CLI::ExistingFile);
  auto& c = o->planner;
  sub->add_option("--planner", c.planner,
                  "cmg | trrrt | rrt | RRTConnect | BKPIECE1 | PRMstar | BITstar (OMPL)")
      ->capture_default_str();
  sub->add_option("--time-limit", c.time_limit, "seconds of search")->capture_default_str();
  sub->add_option("--max-iterations", c.max_iterations, "extensions (0 = no limit)")
      ->check(kNonNegativeInteger)
      ->capture_default_str();
  sub->add_option("--seed", c.seed, "planner seed")
      ->check(kNonNegativeInteger)
      ->capture_default_str();
  sub->add_option("--out", o->out_dir, "output folder (default out/<name>-<planner>-s<seed>)");
  sub->add_flag("--quiet", o->quiet, "no progress line");
  sub->add_flag("--verify", o->verify,
                "replay the path in MuJoCo with the FCL cross-check (writes <name>.replay.json)");
  sub->add_flag("--render", o->render, "render a frame strip of the path (<name>.strip.png)");
  sub->add_flag("--tree", o->tree,
                "write the explored tree, solved or not (<name>.tree: parent + pose per node; cmg, "
                "trrrt, rrt)");
  sub->add_option("--batch", c.batch,
                  "extensions per parallel round (results depend on it, not on threads)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--eta", c.extend.eta, "step length (chart metric, normalized units/radians)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--max-steps", c.extend.max_steps, "steps per extension")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--node-margin", c.extend.node_margin,
                  "contact steps accept a node only at F > -node_margin * delta (edges between "
                  "nodes are certified at -delta); in (0, 1)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--deep-margin", c.extend.deep_margin,
                  "accept a retraction that cannot reach the node margin when F > -deep_margin * "
                  "delta (tunnels tighter than the margin); 0 = off, else in [node margin, 1)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option(
         "--retraction", o->retraction,
         "gauss-newton: least squares on the penetrating samples | projection: least-norm "
         "correction meeting every contact's linearized constraint (holds tighter tunnels) | "
         "adam: TR-RRT's 50 Adam steps on the squared contact distances | gauss-newton-adam: "
         "gauss-newton, then adam from the stepped pose when it fails")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--retract-target", c.extend.retract_target,
                  "gauss-newton aims the penetrating samples at this x delta (> 0: off the "
                  "surface, 0: on it); in (-node_margin, 1)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--step-halvings", c.extend.step_halvings,
                  "retry a step whose retraction or edge fails at half the length, up to this many "
                  "times")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--reverse-contacts", c.extend.reverse_contacts,
                  "the extension also projects and retracts on the static part's samples inside "
                  "the moving part (reverse direction), not only the moving part's (true/false)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--section-search", c.extend.section_search,
                  "when a retraction fails, a compass search of at most this many oracle queries "
                  "over the cross-section orthogonal to the step (very narrow tunnels); 0 = off")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--clustering", o->clustering,
                  "contact rows -> constraints: greedy (deepest first, by direction) | kmeans "
                  "(TR-RRT: K-means, k in {2, 3} by silhouette, centres as constraints)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_flag("--no-tangent-cone", o->no_tangent_cone,
                "project onto all contact constraints (TR-RRT) instead of the tangent cone")
      ->group("Planner");
  sub->add_option("--initial-refines", c.initial_refines, "Refine calls before the search (cmg)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--refine-factor", c.refine_factor,
                  "refine when refine work * factor < expansion work (cmg)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--rotation-interval", c.rotation_interval,
                  "extensions between random frame rotations (0 = off)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option(
         "--workspace", o->workspace,
         "translation sampling half-width (normalized); auto = max(1, largest |x|, |y|, |z| "
         "of start and goal) + 1: the assembly, start and goal with one radius to "
         "spare")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--box-measure", c.box_measure,
                  "cmg: chart (paper: uniform in a box's chart coordinates) | haar (boxes and "
                  "points uniform under translation x Haar rotation)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--goal-test", c.goal_test,
                  "pose: reach the goal pose | disassembled: stop once the convex hulls are "
                  "apart and neither bounding box holds the other (Assemble-Them-All)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--goal-bias", c.goal_bias, "probability that a sample is the goal")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--refine-scale", c.refine_scale,
                  "cmg: keep a box iff |F(centre)| < scale * D/2 (1 = the paper; < 1 prunes "
                  "harder, concentrating samples near contact)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--uniform-fraction", c.uniform_fraction,
                  "cmg: probability of a uniform sample instead of a box sample")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--lazy-edges", c.lazy_edges,
                  "certify a tree edge only when a path to the goal uses it (a failing edge is "
                  "repaired, see --lazy-repair-depth, or else its subtree is cut off); the path is "
                  "certified edge by edge before it counts (true/false)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--lazy-repair-depth", c.lazy_repair_depth,
                  "lazy edges: split a failed edge at retracted midpoints at most this many "
                  "times before its subtree is cut off (0 = cut at once)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--manifold-steps", c.manifold_steps,
                  "cmg: Newton steps carrying each box sample onto the contact manifold F = 0 "
                  "(0 = off: the paper's point uniform in its box)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--local-fraction", c.local_fraction,
                  "probability that an extension starts from a node of a thinly filled "
                  "translation cell (uniform over occupied cells) toward a target near it, "
                  "instead of from a sample's nearest node (narrow tunnels); 0 = off (the paper)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--local-cell", c.local_cell, "--local-fraction: cell edge (normalized units)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--local-radius", c.local_radius,
                  "--local-fraction: standard deviation of the target around the node (chart "
                  "units: normalized, radians)")
      ->capture_default_str()
      ->group("Planner");
  sub->add_option("--shortcut-attempts", o->shortcut_attempts, "random shortcut attempts")
      ->capture_default_str()
      ->group("Output");
  sub->add_option("--output-resolution", o->output_resolution,
                  "max sample displacement between written poses (normalized)")
      ->capture_default_str()
      ->group("Output");
  sub->add_option("--validation-resolution", o->validation_resolution,
                  "max sample displacement between re-validation checks (normalized)")
      ->capture_default_str()
      ->group("Output");
  add_exact_check_options(*sub, o->exact);
  sub->add_option("--exact-repair", o->repair.target,
                  "after shortcutting, move the path poses whose exact depth is below -this x "
                  "delta (least-norm corrections on the exact contacts; a moved pose is kept only "
                  "if its edges still certify); 0 = off, else in (0, 1]; uses --exact-samples and "
                  "--exact-below (--exact-samples 0: off)")
      ->capture_default_str()
      ->group("Exact check");
  sub->add_option("--repair-max-move", o->repair.max_move,
                  "exact repair: a pose moves at most this far from where it was (displacement "
                  "bound, x delta); 0 = no limit (edges longer than --output-resolution are split)")
      ->capture_default_str()
      ->group("Exact check");
  sub->add_option("--repair-edge-limit", o->repair.edge_limit,
                  "exact repair: the edges with a deep end are bisected until the exact depth's "
                  "Lipschitz bound keeps them above -this x delta; deeper interpolants become "
                  "poses and are repaired; in (0, 1]")
      ->capture_default_str()
      ->group("Exact check");
  sub->add_option("--exact-retries", o->exact_retries,
                  "when the exact check puts the path beyond delta, search again with derived "
                  "seeds up to this many times in the time left, and keep the first path within "
                  "delta (else the shallowest); 0 = off")
      ->capture_default_str()
      ->group("Exact check");
  add_setup_options(*sub, o->setup);
  return [o]() { return run_plan(*o); };
}

}  // namespace cmg::app
