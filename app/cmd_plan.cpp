// `cmg plan`: plan a disassembly path through the plan pipeline (planner/pipeline/plan_pipeline.h),
// write the path and its JSON report (also on failure or Ctrl-C), and optionally replay and
// render it.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/help_levels.h"
#include "app/interrupt.h"
#include "app/oom_report.h"
#include "app/options.h"
#include "app/plan_options.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "planner/pipeline/plan_pipeline.h"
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

// The command line's sink: stderr, plus the out-of-memory reports (app/oom_report.h) and the
// early config.json, so a crash still leaves them in the output folder.
class CliPlanSink : public StderrPlanSink {
 public:
  CliPlanSink(const PlanOptions& o, std::string stem)
      : StderrPlanSink(o.quiet), o_(o), stem_(std::move(stem)) {}
  std::filesystem::path out_dir, report_file;

  void preparing(const PlannerConfig& pc) override {
    out_dir = o_.out_dir.empty() ? default_plan_dir(stem_, pc) : std::filesystem::path(o_.out_dir);
    report_file = sidecar_file(std::filesystem::absolute(out_dir / (stem_ + ".path")));
    std::filesystem::create_directories(out_dir);
    set_oom_report(
        report_file,
        json{{"format", "cmg-path-1"},
             {"planner", pc.planner},
             {"seed", pc.seed},
             {"problem_file", std::filesystem::absolute(o_.problem_file).string()},
             {"solved", false},
             {"status", to_string(PlanStatus::kCrash)},
             {"status_code", static_cast<int>(PlanStatus::kCrash)},
             {"message", "out of memory while preparing the problem (SDF grids, samples)"},
             {"memory", {{"out_of_memory", true}, {"limit_bytes", pc.memory_limit}}}}
                .dump(2) +
            "\n");
    memory_limit_ = pc.memory_limit;
  }
  void report_started(const json& report) override {
    write_file_atomic(out_dir / "config.json", plan_config_json(report).dump(2) + "\n");
    // Out of memory from here on leaves this report (the full one replaces it), naming the cause.
    json oom = report;
    oom["solved"] = false;
    oom["status"] = to_string(PlanStatus::kCrash);
    oom["status_code"] = static_cast<int>(PlanStatus::kCrash);
    oom["message"] = "out of memory";
    oom["memory"] = {{"out_of_memory", true}, {"limit_bytes", memory_limit_}};
    set_oom_report(report_file, oom.dump(2) + "\n");
  }

 private:
  const PlanOptions& o_;
  std::string stem_;
  std::size_t memory_limit_ = 0;
};

int run_plan(PlanOptions& o) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto since = [](clock::time_point t) {
    return std::chrono::duration<double>(clock::now() - t).count();
  };
  {
    // Bad options fail before the problem is loaded.
    PlanOptions checked = o;
    resolve_strict(checked);
    resolve_planner(checked);
    resolve(checked.setup);
  }
  Problem problem = load_problem(o.problem_file);
  check_closed_meshes(problem);
  const double load_s = since(t0);
  CliPlanSink sink(o, problem.name.empty() ? "path" : problem.name);
  // Until the report is written: Ctrl-C stops the search, the retries and the replay cleanly.
  const InterruptScope interrupt;
  PlanRun run = plan(std::move(problem), o, &sink, interrupt.flag());
  sink.finish_line();
  const PlanOptions& ro = run.options;
  const PlanResult& result = run.search;
  const Processed& best = run.best;
  PreparedProblem& p = *run.prepared;
  const Normalization& norm = p.normalized.normalization;
  const std::filesystem::path& out_dir = sink.out_dir;
  const std::string& stem = run.stem;
  json& report = run.report;
  write_plan_files(run, out_dir);
  const std::filesystem::path path_file = plan_path_file(run, out_dir);
  const std::filesystem::path report_file = sidecar_file(path_file);
#ifdef CMG_HAVE_RENDER
  if (report.contains("tree_file")) {
    const auto picture = out_dir / (stem + ".tree.png");
    write_tree_picture(p.problem, norm, result.tree, picture);
    report["tree_picture"] = std::filesystem::absolute(picture).string();
  }
#endif
  const bool solved = run.solved, beyond_delta = run.beyond_delta, uncertified = run.uncertified;
  const double kept_margin = run.kept_margin;
  const SetupConfig& setup = run.setup;
  const PlannerConfig& pc = run.config;
  report["times"]["load_s"] = load_s;
  // Proof and pictures of a solved path (when those libraries are built).
  int verify_code = kOk;
  if (solved && ro.verify) {
#ifdef CMG_HAVE_SIM
    sim::ReplayConfig rc;
    rc.cache_dir = setup.cache_dir;
    rc.threads = setup.sdf.threads;
    rc.goal_test = pc.goal_test;
    rc.strict = ro.strict;  // a strict plan is proved strictly
    rc.certify = ro.certify;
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
  if (solved && ro.render) {
#ifdef CMG_HAVE_RENDER
    const auto strip_file = out_dir / (stem + ".strip.png");
    render_strip(p, read_path(path_file, p.problem.path_frame), RenderConfig{}, strip_file);
    report["strip_file"] = strip_file.string();
    std::printf("  strip %s\n", strip_file.string().c_str());
#else
    throw InputError("--render needs the render library (configure with -DCMG_BUILD_RENDER=ON)");
#endif
  }
  report["times"]["total_s"] = since(t0);
  write_plan_report(run, out_dir);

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
        exact_json["within_delta"].get<bool>() ? "within" : "BEYOND", ro.exact_accept,
        p.oracle->config().delta / norm.scale);
  std::printf("  report %s\n", report_file.string().c_str());
  if (run.invalid_endpoint()) {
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
  add_help_levels(*sub, plan_everyday_options());
  return [o, sub]() {
    o->given = given_options(*sub);
    return run_plan(*o);
  };
}

}  // namespace cmg::app
