// The plan pipeline: set-up, searches, post-processing, checks, retries and the report.
#include "planner/pipeline/plan_pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/memory_usage.h"
#include "models/omplapp_problem.h"
#include "models/stop_flag.h"
#include "planner/pipeline/planner_json.h"
#include "planner/postprocess/path_certifier.h"
#include "planner/search/disassembly_test.h"
#ifdef CMG_HAVE_OMPL
#include "planner/search/ompl_baselines.h"
#endif

namespace cmg {

using nlohmann::json;

StderrPlanSink::StderrPlanSink(bool quiet) : quiet_(quiet), tty_(isatty(STDERR_FILENO)) {}

void StderrPlanSink::finish_line() {
  if (line_open_) std::fprintf(stderr, "\n");
  line_open_ = false;
}

void StderrPlanSink::message(const std::string& line) {
  finish_line();
  std::fprintf(stderr, "%s\n", line.c_str());
}

void StderrPlanSink::search_started() {
  last_line_ = -100;
}

void StderrPlanSink::progress(const PlanProgress& pr, const PlannerConfig& pc) {
  if (quiet_) return;
  if (!tty_ && pr.elapsed - last_line_ < 10) return;
  last_line_ = pr.elapsed;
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
               tty_ ? "\r" : "", pr.elapsed, static_cast<unsigned long long>(s.iterations),
               static_cast<unsigned long long>(s.nodes), s.boxes, s.refine_level, s.explored_cells,
               s.farthest_translation, s.farthest_rotation * 180.0 / M_PI, s.best_goal_distance,
               static_cast<double>(resident_bytes()) / mb,
               static_cast<double>(peak_resident_bytes()) / mb,
               static_cast<double>(s.tree_bytes) / mb, static_cast<double>(s.box_bytes) / mb, lazy,
               tty_ ? "   " : "\n");
  line_open_ = tty_;
  std::fflush(stderr);
}

namespace {

json normalization_json(const Normalization& n) {
  return {{"scale", n.scale},
          {"center", {n.center.x(), n.center.y(), n.center.z()}},
          {"moving_offset", {n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z()}}};
}

// An OMPL.app problem's [benchmark] time_limit is the default of --time-limit. Says which limit
// the search gets and where it comes from; returns that source for the report.
std::string apply_problem_time_limit(const Problem& problem, const PlanOptions& o,
                                     PlannerConfig& pc, PlanSink& sink) {
  std::string source = "default";
  if (std::find(o.given.begin(), o.given.end(), "--time-limit") != o.given.end())
    source = "--time-limit";
  else if (problem.time_limit) {
    pc.time_limit = *problem.time_limit;
    source = problem.source_file.filename().string() + " [benchmark] time_limit";
  }
  sink.message("plan: time limit " + message_number(pc.time_limit) + " s (" + source + ")");
  return source;
}

// The report's settings, before anything is planned.
json report_settings(const PreparedProblem& p, const PlanOptions& o, const PlannerConfig& pc,
                     const SetupConfig& setup) {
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
  auto& par = report["parameters"] = to_json(pc);
  par["shortcut_attempts"] = o.shortcut_attempts;
  par["output_resolution"] = o.output_resolution;
  par["validation_resolution"] = o.validation_resolution;
  par["exact_samples"] = o.exact.area_samples;
  par["exact_below"] = o.exact.check_below;
  par["exact_repair"] = o.repair.target;
  par["repair_max_move"] = o.repair.max_move;
  par["repair_edge_limit"] = o.repair.edge_limit;
  par["exact_retries"] = o.exact_retries;
  par["exact_accept"] = o.exact_accept;
  par["strict"] = o.strict;
  par["margin"] = o.margin;
  par["certify_resolution"] = o.certify.resolution;
  report["normalization"] = normalization_json(p.normalized.normalization);
  return report;
}

// The report's outcome: what `run` found (its search, kept path and checks) over `attempts`.
void report_outcome(PlanRun& run, json attempts, double planning_s, json times) {
  json& report = run.report;
  const PlanResult& result = run.search;
  const Processed& best = run.best;
  report["solved"] = run.solved;
  report["status"] = to_string(result.status);
  report["status_code"] = static_cast<int>(result.status);
  report["message"] = result.message;
  report["interrupted"] = run.interrupted;  // Ctrl-C or SIGTERM at any stage
  report["planning_time_s"] = planning_s;
  report["attempts"] = std::move(attempts);
  report["path_file"] = nullptr;
  report["max_penetration"] =
      run.have_path && !best.interrupted ? json(best.max_penetration) : json(nullptr);
  report["path"] = best.path_json;
  report["revalidation"] = best.reval_json;
  report["exact_check"] = best.exact_json;
  report["exact_repair"] = best.repair_json;
  report["times"] = std::move(times);
  report["counts"] = to_json(result.stats);
  report["memory"] = memory_json(result.stats);
  report["memory"]["limit_bytes"] = run.config.memory_limit;
}

}  // namespace

PlanRun plan(Problem problem, const PlanOptions& options, PlanSink* sink_or_null,
             const std::atomic<bool>* stop) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto since = [](clock::time_point t) {
    return std::chrono::duration<double>(clock::now() - t).count();
  };
  PlanSink silent;
  PlanSink& sink = sink_or_null ? *sink_or_null : silent;
  PlanRun run;
  run.options = options;
  PlanOptions& o = run.options;
  resolve_strict(o);
  if (o.strict && !o.quiet && is_omplapp_problem_file(o.problem_file))
    sink.message(
        "plan: strict (an OMPL.app problem: no contact at all; --no-strict for delta's "
        "allowance)");
  PlannerConfig pc = resolve_planner(o);
  pc.memory_limit = address_space_limit();  // the bench's cap: stop the search before it
  const bool auto_ws = o.workspace == "auto";
  [[maybe_unused]] const bool use_ompl = uses_ompl(pc);
  run.setup = resolve(o.setup);
  const std::string time_limit_source = apply_problem_time_limit(problem, o, pc, sink);
  run.stem = problem.name.empty() ? "path" : problem.name;
  sink.preparing(pc);

  const auto t_setup = clock::now();
  run.prepared =
      std::make_shared<PreparedProblem>(prepare_problem(std::move(problem), run.setup, stop));
  PreparedProblem& p = *run.prepared;
  const double setup_s = since(t_setup);
  const Normalization& norm = p.normalized.normalization;
  const Config start = pose_to_config(p.normalized.start);
  const Config goal = pose_to_config(p.normalized.goal);
  if (auto_ws) pc.workspace = auto_workspace(start, goal);
  // An OMPL.app volume bounds the samples unless --workspace says otherwise.
  const bool volume_ws = auto_ws && p.normalized.centroid_bounds.has_value();
  if (volume_ws)
    pc.workspace_box =
        ChartBounds{p.normalized.centroid_bounds->min(), p.normalized.centroid_bounds->max()};
  run.config = pc;
  const char* workspace_rule = volume_ws ? "volume" : auto_ws ? "auto" : "given";
  const double sdf_s = p.static_sdf_stats.seconds + p.moving_sdf_stats.seconds;
  if (p.interrupted) {
    // Ctrl-C while a grid was built: nothing was searched, and without an oracle there are no
    // start and goal clearances. The report is the one of a search stopped at once.
    run.interrupted = true;
    run.search.status = PlanStatus::kAbort;
    run.search.message = "interrupted while building the SDF grids: nothing planned";
    run.report = report_settings(p, o, pc, run.setup);
    run.report["parameters"]["workspace_rule"] = workspace_rule;
    run.report["parameters"]["time_limit_source"] = time_limit_source;
    run.report["start_clearance"] = nullptr;
    run.report["goal_clearance"] = nullptr;
    report_outcome(run, json::array(), 0.0,
                   {{"setup_s", setup_s},
                    {"sdf_s", sdf_s},
                    {"refine_s", 0.0},
                    {"search_s", 0.0},
                    {"postprocess_s", 0.0},
                    {"total_s", since(t0)}});
    return run;
  }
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

  json& report = run.report;
  report = report_settings(p, o, pc, run.setup);
  report["parameters"]["workspace_rule"] = workspace_rule;
  report["parameters"]["time_limit_source"] = time_limit_source;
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
  sink.report_started(report);

  auto progress = [&](const PlanProgress& pr) { sink.progress(pr, pc); };
  std::unique_ptr<DisassemblyTest> disassembly;
  if (pc.goal_test == "disassembled")
    disassembly =
        std::make_unique<DisassemblyTest>(p.normalized.static_part, p.normalized.moving_part);
  auto search = [&](const PlannerConfig& c) {
    sink.search_started();
#ifdef CMG_HAVE_OMPL
    if (use_ompl) return plan_ompl(*p.oracle, start, goal, c, stop);
#endif
    return plan_rrt(*p.oracle, start, goal, c, stop, progress, disassembly.get());
  };
  StateValidity sv(*p.oracle);
  // Post-processing and the independent dense re-validation of one search's path.
  auto process = [&](const PlanResult& r, std::uint64_t seed) {
    if (!o.quiet)
      sink.message("plan: post-processing the path (shortcut, exact repair, checks)...");
    return postprocess(p, sv, o, r.path, seed, stop, certifier.get());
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
  for (int a = 1; a <= o.exact_retries && best.retry_worth() && !stop_requested(stop); ++a) {
    PlannerConfig retry = pc;
    retry.seed = pc.seed + static_cast<std::uint64_t>(a) * 0x9E3779B97F4A7C15ULL;
    retry.time_limit = pc.time_limit - (refine_s + search_s + post_all);
    if (!(retry.time_limit > 0)) break;
    char line[400];
    if (o.strict) {
      margin *= kMarginGrowth;
      p.oracle->set_offset(margin + delta);
      std::snprintf(line, sizeof line,
                    "strict: FCL found a contact on the path; searching again with seed %llu and "
                    "margin %.4g input units (retry %d of %d, %.1f s left)",
                    static_cast<unsigned long long>(retry.seed), margin / norm.scale, a,
                    o.exact_retries, retry.time_limit);
    } else
      std::snprintf(line, sizeof line,
                    "exact check: max penetration %.4g, beyond %.3g x delta (%.4g input units); "
                    "searching again with seed %llu (retry %d of %d, %.1f s left)",
                    best.exact_depth / norm.scale, o.exact_accept,
                    o.exact_accept * p.oracle->config().delta / norm.scale,
                    static_cast<unsigned long long>(retry.seed), a, o.exact_retries,
                    retry.time_limit);
    if (!o.quiet) sink.message(line);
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
  // A success is valid on the grid and within delta by the exact check (unless that is off). A
  // path that only the grid passes is written for inspection but is not solved.
  run.solved = best.solved();
  run.beyond_delta = !o.strict && best.revalidated && !best.exact_within && !best.interrupted;
  run.uncertified = o.strict && best.retry_worth();
  run.have_path = result.status == PlanStatus::kExactSolution;
  if (run.have_path) {
    if (!best.message.empty()) result.message = best.message;
    if (run.beyond_delta) {
      char why[320];
      std::snprintf(why, sizeof why,
                    "not solved: the path is valid on the planner's grid but beyond delta by the "
                    "exact check (max penetration %.4g input units, accepted below %.3g x delta "
                    "= %.4g) after %zu search(es); it is written for inspection only",
                    best.exact_depth / norm.scale, o.exact_accept,
                    o.exact_accept * p.oracle->config().delta / norm.scale, attempts.size());
      result.message = why;
    }
    if (run.uncertified)
      result.message = "not solved: " + best.message + " after " + std::to_string(attempts.size()) +
                       " search(es); it is written for inspection only";
  }
  if (best.interrupted) result.status = PlanStatus::kAbort;  // its path is written, unchecked
  run.interrupted = stop_requested(stop);
  // Ctrl-C during a retry keeps the earlier, checked path (beyond delta by its exact check).
  if (run.interrupted && run.beyond_delta)
    result.message += " (Ctrl-C stopped the exact-check retries)";
  if (o.strict) {
    report["strict"]["margin_normalized"] = kept_margin;
    report["strict"]["margin_input_units"] = kept_margin / norm.scale;
    report["strict_certificate"] = best.certificate_json;
  }
  run.kept_margin = kept_margin;
  run.best = std::move(best);
  run.search = std::move(result);
  report_outcome(run, std::move(attempts), planning_s,
                 {{"setup_s", setup_s},
                  {"sdf_s", sdf_s},
                  {"refine_s", refine_s},
                  {"search_s", search_s},
                  {"postprocess_s", post_s},
                  {"total_s", since(t0)}});
  // What the run hands on (proof, pictures, clearance queries) reads the parts' own surfaces:
  // strict mode's offset belongs to the search (sim::replay_path refuses an offset oracle).
  p.oracle->set_offset(0.0);
  return run;
}

json plan_config_json(const json& report) {
  return {{"setup", report["setup"]}, {"parameters", report["parameters"]}};
}

std::filesystem::path default_plan_dir(const std::string& stem, const PlannerConfig& pc) {
  return std::filesystem::path("out") / (stem + "-" + pc.planner + "-s" + std::to_string(pc.seed));
}

std::filesystem::path plan_path_file(const PlanRun& run, const std::filesystem::path& dir) {
  return std::filesystem::absolute(dir / (run.stem + ".path"));
}

void write_plan_files(PlanRun& run, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  write_file_atomic(dir / "config.json", plan_config_json(run.report).dump(2) + "\n");
  const std::filesystem::path path_file = plan_path_file(run, dir);
  if (run.have_path) {
    write_path(run.best.path, path_file, run.prepared->problem.path_frame);
    run.report["path_file"] = path_file.string();
  }
  if (run.options.tree && !run.search.tree.empty()) {
    const auto tree_file = dir / (run.stem + ".tree");
    write_file_atomic(tree_file, tree_text(run.search, run.prepared->normalized.normalization,
                                           run.prepared->problem.path_frame));
    run.report["tree_file"] = std::filesystem::absolute(tree_file).string();
  }
}

void write_plan_report(const PlanRun& run, const std::filesystem::path& dir) {
  write_file_atomic(sidecar_file(plan_path_file(run, dir)), run.report.dump(2) + "\n");
}

}  // namespace cmg
