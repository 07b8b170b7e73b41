// `cmg plan`: plan a disassembly path, post-process it, re-validate it densely, write the path
// and its JSON report (also on failure or Ctrl-C).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/oom_report.h"
#include "app/options.h"
#include "app/plan_options.h"
#include "app/plan_postprocess.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/memory_usage.h"
#include "models/omplapp_problem.h"
#include "models/path.h"
#include "planner/path_certifier.h"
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
#include "render/tree_picture.h"
#endif

namespace cmg::app {
namespace {

using nlohmann::json;

json normalization_json(const Normalization& n) {
  return {{"scale", n.scale},
          {"center", {n.center.x(), n.center.y(), n.center.z()}},
          {"moving_offset", {n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z()}}};
}

// An OMPL.app problem's [benchmark] time_limit is the default of --time-limit. Says on stderr
// which limit the search gets and where it comes from; returns that source for the report.
std::string apply_problem_time_limit(const Problem& problem, const PlanOptions& o,
                                     PlannerConfig& pc) {
  std::string source = "default";
  if (std::find(o.given.begin(), o.given.end(), "--time-limit") != o.given.end())
    source = "--time-limit";
  else if (problem.time_limit) {
    pc.time_limit = *problem.time_limit;
    source = problem.source_file.filename().string() + " [benchmark] time_limit";
  }
  std::fprintf(stderr, "plan: time limit %s s (%s)\n", message_number(pc.time_limit).c_str(),
               source.c_str());
  return source;
}

int run_plan(PlanOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto since = [](clock::time_point t) {
    return std::chrono::duration<double>(clock::now() - t).count();
  };
  resolve_strict(o);
  if (o.strict && !o.quiet && is_omplapp_problem_file(o.problem_file))
    std::fprintf(stderr,
                 "plan: strict (an OMPL.app problem: no contact at all; --no-strict for "
                 "delta's allowance)\n");
  PlannerConfig pc = resolve_planner(o);
  pc.memory_limit = address_space_limit();  // the bench's cap: stop the search before it
  const bool auto_ws = o.workspace == "auto";
  [[maybe_unused]] const bool use_ompl = uses_ompl(pc);
  const SetupConfig setup = resolve(o.setup);

  Problem problem = load_problem(o.problem_file);
  check_closed_meshes(problem);
  const double load_s = since(t0);
  const std::string time_limit_source = apply_problem_time_limit(problem, o, pc);
  const std::string stem = problem.name.empty() ? "path" : problem.name;
  const std::filesystem::path out_dir =
      o.out_dir.empty() ? std::filesystem::path("out") /
                              (stem + "-" + pc.planner + "-s" + std::to_string(pc.seed))
                        : std::filesystem::path(o.out_dir);
  const std::filesystem::path path_file = std::filesystem::absolute(out_dir / (stem + ".path"));
  const std::filesystem::path report_file = sidecar_file(path_file);

  std::filesystem::create_directories(out_dir);
  set_oom_report(report_file,
                 json{{"format", "cmg-path-1"},
                      {"planner", pc.planner},
                      {"seed", pc.seed},
                      {"problem_file", std::filesystem::absolute(o.problem_file).string()},
                      {"solved", false},
                      {"status", to_string(PlanStatus::kCrash)},
                      {"status_code", static_cast<int>(PlanStatus::kCrash)},
                      {"message", "out of memory while preparing the problem (SDF grids, samples)"},
                      {"memory", {{"out_of_memory", true}, {"limit_bytes", pc.memory_limit}}}}
                         .dump(2) +
                     "\n");
  const auto t_setup = clock::now();
  PreparedProblem p = prepare_problem(std::move(problem), setup);
  const double setup_s = since(t_setup);
  const Normalization& norm = p.normalized.normalization;
  const Config start = pose_to_config(p.normalized.start);
  const Config goal = pose_to_config(p.normalized.goal);
  if (auto_ws) pc.workspace = auto_workspace(start, goal);
  // Strict mode: the oracle works around the surface G = margin + delta, so valid means
  // G > margin, and the FCL certificate on the raw meshes decides success.
  const double delta = p.oracle->config().delta;
  double margin = 0.0;
  std::unique_ptr<PathCertifier> certifier;
  if (o.strict) {
    margin =
        strict_margin(o, p.static_sdf->spacing(), p.moving_sdf ? p.moving_sdf->spacing() : 0.0);
    p.oracle->set_offset(margin + delta);
    // Certified along the motion the written file's consumers interpolate (its frame's origin).
    certifier = std::make_unique<PathCertifier>(
        p.normalized.static_part, p.normalized.moving_part,
        p.normalized.normalization.to_moving_normalized(p.problem.path_frame.offset));
  }
  const double offset = p.oracle->config().offset;
  double kept_margin = margin;  // the margin of the search whose path is kept
  // An OMPL.app volume bounds the samples unless --workspace says otherwise.
  const bool volume_ws = auto_ws && p.normalized.centroid_bounds.has_value();
  if (volume_ws)
    pc.workspace_box =
        ChartBounds{p.normalized.centroid_bounds->min(), p.normalized.centroid_bounds->max()};

  json report;
  report["format"] = "cmg-path-1";
  report["planner"] = pc.planner;
  report["seed"] = pc.seed;
  report["problem_file"] = std::filesystem::absolute(o.problem_file).string();
  report.update(p.problem.path_frame.to_json());  // the frame of the path file's poses
  report["problem"] = {{"name", p.problem.name},
                       {"category", p.problem.category},
                       {"units", p.problem.units},
                       {"puzzle", p.problem.puzzle},
                       {"meshes",
                        {{"static", mesh_json(p.problem.static_report)},
                         {"moving", mesh_json(p.problem.moving_report)}}}};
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
  report["parameters"]["exact_accept"] = o.exact_accept;
  report["parameters"]["workspace_rule"] = volume_ws ? "volume" : auto_ws ? "auto" : "given";
  report["parameters"]["time_limit_source"] = time_limit_source;
  report["parameters"]["strict"] = o.strict;
  report["parameters"]["margin"] = o.margin;
  report["parameters"]["certify_resolution"] = o.certify.resolution;
  report["normalization"] = normalization_json(norm);
  // The grids' clearance (without strict mode's offset), in input units.
  auto raw_clearance = [&](const Pose& pose) {
    const double f = p.oracle->combined_clearance(pose.isometry());
    return (o.strict ? f + offset : f) / norm.scale;
  };
  report["start_clearance"] = raw_clearance(p.normalized.start);
  report["goal_clearance"] = raw_clearance(p.normalized.goal);
  if (o.strict)
    report["strict"] = {{"margin_normalized", margin},
                        {"margin_input_units", margin / norm.scale},
                        {"margin_rule", o.margin == "auto" ? "auto" : "given"},
                        {"delta_normalized", delta},
                        {"offset_normalized", offset}};
  write_file_atomic(
      out_dir / "config.json",
      json{{"setup", report["setup"]}, {"parameters", report["parameters"]}}.dump(2) + "\n");

  // Out of memory from here on leaves this report (the full one replaces it), naming the cause.
  {
    json oom = report;
    oom["solved"] = false;
    oom["status"] = to_string(PlanStatus::kCrash);
    oom["status_code"] = static_cast<int>(PlanStatus::kCrash);
    oom["message"] = "out of memory";
    oom["memory"] = {{"out_of_memory", true}, {"limit_bytes", pc.memory_limit}};
    set_oom_report(report_file, oom.dump(2) + "\n");
  }
  // Until the report is written: Ctrl-C stops the search, the retries and the replay cleanly.
  const InterruptScope interrupt;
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
    // Cells and reach grow while the part threads through tunnels, long before the distance
    // to the goal moves (docs/planner.md, "Progress").
    constexpr double mb = 1024.0 * 1024.0;
    std::fprintf(stderr,
                 "%s[%7.1fs] iter %llu  nodes %llu  boxes %zu (level %d)  cells %zu  reach %.3f / "
                 "%.0f deg  closest to goal %.4f  mem %.0f MB (peak %.0f; tree %.0f, boxes "
                 "%.0f)%s%s",
                 tty ? "\r" : "", pr.elapsed, static_cast<unsigned long long>(s.iterations),
                 static_cast<unsigned long long>(s.nodes), s.boxes, s.refine_level,
                 s.explored_cells, s.farthest_translation, s.farthest_rotation * 180.0 / M_PI,
                 s.best_goal_distance, static_cast<double>(resident_bytes()) / mb,
                 static_cast<double>(peak_resident_bytes()) / mb,
                 static_cast<double>(s.tree_bytes) / mb, static_cast<double>(s.box_bytes) / mb,
                 lazy, tty ? "   " : "\n");
    std::fflush(stderr);
  };
  std::unique_ptr<DisassemblyTest> disassembly;
  if (pc.goal_test == "disassembled")
    disassembly =
        std::make_unique<DisassemblyTest>(p.normalized.static_part, p.normalized.moving_part);
  auto search = [&](const PlannerConfig& c) {
#ifdef CMG_HAVE_OMPL
    if (use_ompl) return plan_ompl(*p.oracle, start, goal, c, interrupt.flag());
#endif
    return plan_rrt(*p.oracle, start, goal, c, interrupt.flag(), progress, disassembly.get());
  };
  StateValidity sv(*p.oracle);
  // Post-processing and the independent dense re-validation of one search's path.
  auto process = [&](const PlanResult& r, std::uint64_t seed) {
    if (!o.quiet)
      std::fprintf(stderr, "%splan: post-processing the path (shortcut, exact repair, checks)...\n",
                   tty ? "\n" : "");
    return postprocess(p, sv, o, r.path, seed, interrupt.flag(), certifier.get());
  };

  PlanResult result = search(pc);
  if (result.status == PlanStatus::kInvalidStart || result.status == PlanStatus::kInvalidGoal) {
    // The planner speaks normalized units; the user's file is in input units.
    const bool at_start = result.status == PlanStatus::kInvalidStart;
    const double f = report[at_start ? "start_clearance" : "goal_clearance"].get<double>();
    char units[240];
    if (o.strict)
      std::snprintf(units, sizeof units,
                    "%s is not free under strict mode's rule: grid clearance %.6g, margin %.6g "
                    "(input units)",
                    at_start ? "start" : "goal", f, margin / norm.scale);
    else
      std::snprintf(units, sizeof units, " (in input units: penetration %.6g, delta %.6g)", -f,
                    p.oracle->config().delta / norm.scale);
    result.message = o.strict ? std::string(units) : result.message + units;
  }
  // Refine + search and post-processing over every attempt; the kept path's post-processing is
  // not planning time, the others' is (it decided to search again).
  double refine_s = result.stats.refine_seconds, search_s = result.stats.search_seconds;
  double post_all = 0;
  Processed best;
  json attempts = json::array();
  if (result.status == PlanStatus::kExactSolution) best = process(result, pc.seed);
  post_all += best.seconds;
  attempts.push_back(attempt_json(pc.seed, result, best));
  if (o.strict) attempts.back()["margin_normalized"] = margin;
  // A path the exact check puts beyond delta is replaced by a new search's, if one is within it
  // (or shallower), in the time left.
  for (int a = 1; a <= o.exact_retries && best.retry_worth() && !interrupt.interrupted(); ++a) {
    PlannerConfig retry = pc;
    retry.seed = pc.seed + static_cast<std::uint64_t>(a) * 0x9E3779B97F4A7C15ULL;
    retry.time_limit = pc.time_limit - (refine_s + search_s + post_all);
    if (!(retry.time_limit > 0)) break;
    if (o.strict) {
      margin *= kMarginGrowth;
      p.oracle->set_offset(margin + delta);
      if (!o.quiet)
        std::fprintf(stderr,
                     "strict: FCL found a contact on the path; searching again with seed %llu and "
                     "margin %.4g input units (retry %d of %d, %.1f s left)\n",
                     static_cast<unsigned long long>(retry.seed), margin / norm.scale, a,
                     o.exact_retries, retry.time_limit);
    } else if (!o.quiet)
      std::fprintf(stderr,
                   "exact check: max penetration %.4g, beyond %.3g x delta (%.4g input units); "
                   "searching again with seed %llu (retry %d of %d, %.1f s left)\n",
                   best.exact_depth / norm.scale, o.exact_accept,
                   o.exact_accept * p.oracle->config().delta / norm.scale,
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
    if (o.strict) attempts.back()["margin_normalized"] = margin;
    const bool better =
        o.strict ? pr.certified
                 : pr.revalidated && (pr.exact_within || pr.exact_depth < best.exact_depth);
    if (better) {
      kept_margin = margin;
      best = std::move(pr);
      result = std::move(r);
    }
  }
  const double post_s = best.seconds;
  const double planning_s = refine_s + search_s + (post_all - post_s);
  if (tty && !o.quiet) std::fprintf(stderr, "\n");
  // A success is valid on the grid and within delta by the exact check (unless that is off). A
  // path that only the grid passes is written for inspection but is not solved (before session
  // 26 it was, with "BEYOND delta" in the report, and replay then failed it).
  const bool solved = best.solved();
  const bool beyond_delta =
      !o.strict && best.revalidated && !best.exact_within && !best.interrupted;
  const bool uncertified = o.strict && best.retry_worth();
  const bool have_path = result.status == PlanStatus::kExactSolution;
  if (have_path) {
    if (!best.message.empty()) result.message = best.message;
    if (beyond_delta) {
      char why[320];
      std::snprintf(why, sizeof why,
                    "not solved: the path is valid on the planner's grid but beyond delta by the "
                    "exact check (max penetration %.4g input units, accepted below %.3g x delta "
                    "= %.4g) after %zu search(es); it is written for inspection only",
                    best.exact_depth / norm.scale, o.exact_accept,
                    o.exact_accept * p.oracle->config().delta / norm.scale, attempts.size());
      result.message = why;
    }
    if (uncertified)
      result.message = "not solved: " + best.message + " after " + std::to_string(attempts.size()) +
                       " search(es); it is written for inspection only";
    write_path(best.path, path_file, p.problem.path_frame);
  }
  if (best.interrupted) result.status = PlanStatus::kAbort;  // its path is written, unchecked
  // Ctrl-C during a retry keeps the earlier, checked path (beyond delta by its exact check).
  if (interrupt.interrupted() && beyond_delta)
    result.message += " (Ctrl-C stopped the exact-check retries)";
  if (o.tree && !result.tree.empty()) {
    const std::string text = tree_text(result, norm, p.problem.path_frame);
    write_file_atomic(out_dir / (stem + ".tree"), text);
    report["tree_file"] = std::filesystem::absolute(out_dir / (stem + ".tree")).string();
#ifdef CMG_HAVE_RENDER
    std::vector<Pose> nodes;
    nodes.reserve(result.tree.size());
    for (const auto& q : result.tree) nodes.push_back(norm.to_world(config_to_pose(q)));
    const auto picture = out_dir / (stem + ".tree.png");
    write_png(draw_tree_picture(p.problem.static_mesh.transformed(p.problem.static_pose.isometry()),
                                p.problem.moving_mesh, nodes, p.problem.goal),
              picture);
    report["tree_picture"] = std::filesystem::absolute(picture).string();
#endif
  }
  report["solved"] = solved;
  report["status"] = to_string(result.status);
  report["status_code"] = static_cast<int>(result.status);
  report["message"] = result.message;
  report["interrupted"] = interrupt.interrupted();  // Ctrl-C or SIGTERM at any stage
  report["planning_time_s"] = planning_s;
  report["attempts"] = attempts;
  report["path_file"] = have_path ? json(path_file.string()) : json(nullptr);
  report["max_penetration"] =
      have_path && !best.interrupted ? json(best.max_penetration) : json(nullptr);
  report["path"] = best.path_json;
  report["revalidation"] = best.reval_json;
  report["exact_check"] = best.exact_json;
  report["exact_repair"] = best.repair_json;
  if (o.strict) {
    report["strict"]["margin_normalized"] = kept_margin;
    report["strict"]["margin_input_units"] = kept_margin / norm.scale;
    report["strict_certificate"] = best.certificate_json;
  }
  report["times"] = {{"load_s", load_s},
                     {"setup_s", setup_s},
                     {"sdf_s", p.static_sdf_stats.seconds + p.moving_sdf_stats.seconds},
                     {"refine_s", refine_s},
                     {"search_s", search_s},
                     {"postprocess_s", post_s},
                     {"total_s", since(t0)}};
  report["counts"] = to_json(result.stats);
  report["memory"] = memory_json(result.stats);
  report["memory"]["limit_bytes"] = pc.memory_limit;
  // Proof and pictures of a solved path (when those libraries are built).
  int verify_code = kOk;
  if (solved && o.verify) {
#ifdef CMG_HAVE_SIM
    sim::ReplayConfig rc;
    rc.cache_dir = setup.cache_dir;
    rc.threads = setup.sdf.threads;
    rc.goal_test = pc.goal_test;
    rc.strict = o.strict;  // a strict plan is proved strictly
    rc.certify = o.certify;
    // The proof judges the parts' own surfaces, as `cmg replay` does: strict planning's offset
    // (its margin) belongs to the search, and read through it every pose looked 0.007 deeper.
    p.oracle->set_offset(0.0);
    const sim::ReplayReport rr =
        sim::replay_path(p, read_path(path_file, p.problem.path_frame), rc, interrupt.flag());
    const auto replay_file = out_dir / (stem + ".replay.json");
    write_file_atomic(replay_file, sim::to_json(rr).dump(2) + "\n");
    report["verification"] = {{"verdict", rr.verdict}, {"report_file", replay_file.string()}};
    std::printf("%s", sim::summary(rr).c_str());
    if (rr.verdict != "pass") verify_code = rr.verdict == "interrupted" ? kInterrupted : kFailed;
#else
    throw InputError("--verify needs the sim library (configure with -DCMG_BUILD_SIM=ON)");
#endif
  }
  if (solved && o.render) {
#ifdef CMG_HAVE_RENDER
    const auto strip_file = out_dir / (stem + ".strip.png");
    render_strip(p, read_path(path_file, p.problem.path_frame), RenderConfig{}, strip_file);
    report["strip_file"] = strip_file.string();
    std::printf("  strip %s\n", strip_file.string().c_str());
#else
    throw InputError("--render needs the render library (configure with -DCMG_BUILD_RENDER=ON)");
#endif
  }
  write_file_atomic(report_file, report.dump(2) + "\n");

  std::printf("%s: %s after %.2f s (%llu iterations, %llu nodes, %zu boxes)\n", pc.planner.c_str(),
              solved && interrupt.interrupted()         ? "SOLVED, then INTERRUPTED"
              : solved                                  ? "SOLVED"
              : beyond_delta && interrupt.interrupted() ? "INTERRUPTED, not solved (beyond delta)"
              : beyond_delta                            ? "not solved (beyond delta)"
              : uncertified                             ? "not solved (FCL contact)"
              : result.status == PlanStatus::kAbort     ? "INTERRUPTED, not solved"
                                                        : "not solved",
              report["planning_time_s"].get<double>(),
              static_cast<unsigned long long>(result.stats.iterations),
              static_cast<unsigned long long>(result.stats.nodes), result.stats.boxes);
  std::printf("  %s\n", result.message.c_str());
  const json& path_json = best.path_json;
  const json& exact_json = best.exact_json;
  if (!path_json.is_null() && best.interrupted)
    std::printf("  path %s: %zu poses, NOT CHECKED (interrupted)\n", path_file.string().c_str(),
                path_json["poses"].get<std::size_t>());
  else if (!path_json.is_null())
    std::printf("  path %s: %zu poses, max penetration %.4g (input units), re-validation %s\n",
                path_file.string().c_str(), path_json["poses"].get<std::size_t>(),
                best.max_penetration, best.revalidated ? "passed" : "FAILED");
  if (!best.certificate_json.is_null()) {
    const json& c = best.certificate_json;
    std::printf(
        "  strict: FCL %s: %zu poses, %zu motions (%zu continuous, %zu discrete at %.3g), "
        "%llu + %llu checks in %.2f s, min distance %.4g (input units), margin %.4g\n",
        c["certified"].get<bool>() ? "certified" : "FOUND A CONTACT", c["poses"].get<std::size_t>(),
        c["motions"].get<std::size_t>(), c["continuous_motions"].get<std::size_t>(),
        c["discrete_motions"].get<std::size_t>(), c["resolution_input_units"].get<double>(),
        c["collision_checks"].get<unsigned long long>(),
        c["distance_checks"].get<unsigned long long>(), c["seconds"].get<double>(),
        c["min_distance_input_units"].is_null() ? 0.0 : c["min_distance_input_units"].get<double>(),
        kept_margin / norm.scale);
  }
  if (!exact_json.is_null())
    std::printf(
        "  exact point depth: max penetration %.4g (input units) over %zu deep poses, %s "
        "%.3g x delta (delta %.4g input units)\n",
        exact_json["max_penetration"].get<double>(), exact_json["poses_checked"].get<std::size_t>(),
        exact_json["within_delta"].get<bool>() ? "within" : "BEYOND", o.exact_accept,
        p.oracle->config().delta / norm.scale);
  std::printf("  report %s\n", report_file.string().c_str());
  if (result.status == PlanStatus::kInvalidStart || result.status == PlanStatus::kInvalidGoal) {
    std::cerr << "error: " << result.message << "\n";
    return kInputError;
  }
  // Every Ctrl-C (kAbort comes from one), also one that stopped only the retries or came after the
  // checks: the report and the kept path are complete, but the run did not do all it was asked.
  if (interrupt.interrupted()) return kInterrupted;
  return solved ? verify_code : kFailed;
}

}  // namespace

Runner register_plan(CLI::App& root) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = root.add_subcommand("plan", "Plan a disassembly path (CMG-RRT or a baseline)");
  add_plan_options(*sub, *o);
  return [o, sub]() {
    o->given = given_options(*sub);
    return run_plan(*o);
  };
}

}  // namespace cmg::app
