// `cmg bench`: benchmark sweeps (instances x planners x seeds, one `cmg plan` process per run)
// and their reports (OMPL benchmark logs, Markdown, CSV). The harness is bench/harness/.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/options.h"
#include "app/plan_options.h"
#include "bench/harness/report.h"
#include "bench/harness/runner.h"
#include "models/atomic_file.h"
#include "models/error.h"
#ifdef CMG_HAVE_OMPL
#include "planner/search/ompl_baselines.h"
#endif

namespace cmg::app {
namespace {

namespace fs = std::filesystem;
using namespace cmg::bench;

struct BenchRunOptions {
  std::string spec_file;
  std::string preset;
  std::vector<std::string> instances;
  std::vector<std::string> planners;  ///< planner labels to run (empty: all)
  std::string shard = "1/1";
  std::string out_dir;
  int jobs = 0;
  std::string executable = "/proc/self/exe";
  double kill_after = 5.0;
  bool dry_run = false;
  bool no_progress = false;
};

struct BenchReportOptions {
  std::vector<std::string> dirs;
  std::string out_dir;
};

/// Every planner name `cmg plan --planner` accepts (the one list the harness checks against).
std::vector<std::string> known_planners() {
  std::vector<std::string> names = {"cmg", "trrrt", "rrt"};
#ifdef CMG_HAVE_OMPL
  for (const auto& n : ompl_planner_names()) names.push_back(n);
#endif
  return names;
}

/// Asks `cmg plan`'s own parser and checks whether each planner's overrides are options it knows,
/// with values in range, that this planner reads, so a mistake fails before the sweep instead of
/// in every run.
void check_overrides(const BenchSpec& spec) {
  for (const auto& p : spec.planners) {
    nlohmann::json params = spec.params;
    for (const auto& [k, v] : p.params.items()) params[k] = v;
    CLI::App plan;
    PlanOptions options;
    add_plan_options(plan, options);
    std::vector<std::string> args = {spec.instances.front(), "--planner", p.planner};
    for (auto& a : plan_arguments(params)) args.push_back(std::move(a));
    std::reverse(args.begin(), args.end());
    const std::string who = "planner \"" + p.label + "\": `cmg plan` rejects its parameters: ";
    try {
      plan.parse(args);
      options.given = given_options(plan);
      resolve_strict(options);
      resolve_planner(options);
    } catch (const CLI::ParseError& e) {
      throw InputError(who + e.what());
    } catch (const InputError& e) {
      throw InputError(who + e.what());
    }
  }
}

fs::path default_dataset_dir() {
  if (const char* env = std::getenv("CMG_DATASET_DIR"); env && *env) return env;
  return fs::path(CMG_DEFAULT_DATASET_DIR).lexically_normal();
}

int print_reports(const SweepData& data, const fs::path& out) {
  const ReportFiles files = write_reports(data, out);
  std::size_t solved = 0;
  for (const auto& r : data.results) solved += r.solved;
  std::printf("%zu of %zu runs finished, %zu solved\n  report %s\n  runs   %s\n",
              data.results.size(), data.expected, solved, files.markdown.string().c_str(),
              files.csv.string().c_str());
  std::printf("  OMPL logs %s/*.log (%zu): ompl_benchmark_statistics -d bench.db %s/*.log\n",
              (out / "ompl").string().c_str(), files.ompl_logs.size(),
              (out / "ompl").string().c_str());
  return kOk;
}

int run_bench(const BenchRunOptions& o) {
  if (o.spec_file.empty() == o.preset.empty())
    throw InputError("give either a spec file or --preset (" +
                     std::string(o.spec_file.empty() ? "neither" : "both") + " given)");
  BenchSpec spec =
      o.preset.empty() ? load_spec(o.spec_file) : preset(o.preset, default_dataset_dir());
  if (!o.instances.empty()) spec.instances = o.instances;
  if (o.jobs > 0) spec.jobs = o.jobs;
  validate(spec, known_planners());
  // NaN or 1e308 turned the SIGKILL off (a run that ignores SIGTERM then never ends).
  if (!(o.kill_after >= 0 && o.kill_after <= 3600))
    throw InputError("--kill-after must be in [0, 3600] seconds, got " +
                     message_number(o.kill_after));
  const Shard shard = parse_shard(o.shard);
  spec = resolve(spec);
  check_overrides(spec);
  std::string exe = o.executable;
  if (exe == "/proc/self/exe") exe = fs::read_symlink("/proc/self/exe").string();
  if (::access(exe.c_str(), X_OK) != 0)
    throw InputError("--executable " + exe + " is not executable");
  const auto all = make_run_list(spec);
  auto runs = select_shard(all, shard);
  if (!o.planners.empty()) {
    // Runs keep their ids and hashes, so a sweep can be done one planner at a time in the same
    // folder (e.g. a slow baseline on one core while the rest waits for a new build).
    for (const auto& label : o.planners)
      if (std::none_of(spec.planners.begin(), spec.planners.end(),
                       [&](const PlannerEntry& p) { return p.label == label; }))
        throw InputError("--planners: the spec has no planner labelled \"" + label + "\"");
    std::erase_if(runs, [&](const Run& r) {
      return std::find(o.planners.begin(), o.planners.end(), r.label) == o.planners.end();
    });
  }
  const fs::path out =
      o.out_dir.empty() ? fs::path("out") / ("bench-" + spec.name) : fs::path(o.out_dir);
  if (o.dry_run) {
    std::printf("# %zu of %zu runs (shard %d/%d), spec hash %s\n", runs.size(), all.size(),
                shard.index, shard.count, spec_hash(spec).c_str());
    for (const auto& r : runs) {
      std::printf("%zu %s", r.index, r.id.c_str());
      for (const auto& a : plan_command(r, spec, exe, out / "runs" / r.id))
        std::printf(" %s", a.c_str());
      std::printf("\n");
    }
    return kOk;
  }
  prepare_sweep_dir(spec, out);
  RunnerOptions ro;
  ro.executable = exe;
  ro.out_dir = out;
  ro.jobs = spec.jobs;
  ro.kill_after_s = o.kill_after;
  ro.progress = !o.no_progress;
  SweepSummary sum;
  {
    const InterruptScope interrupt;
    ro.interrupt = interrupt.flag();
    sum = run_sweep(spec, runs, ro);
  }
  std::printf("shard %d/%d: %zu runs, %zu resumed, %zu run now (%zu solved)%s\n", shard.index,
              shard.count, sum.selected, sum.skipped, sum.executed, sum.solved,
              sum.interrupted ? ", INTERRUPTED" : "");
  print_reports(load_sweeps({out}), out);
  return sum.interrupted ? kInterrupted : kOk;
}

int report_bench(const BenchReportOptions& o) {
  std::vector<fs::path> dirs(o.dirs.begin(), o.dirs.end());
  const fs::path out = o.out_dir.empty() ? dirs.front() : fs::path(o.out_dir);
  const SweepData data = load_sweeps(dirs);
  if (!o.out_dir.empty() && out != dirs.front()) {
    // The merged folder is a sweep folder too (spec.json + every result record, not the run
    // logs), so it can be reported, merged or resumed again.
    prepare_sweep_dir(data.spec, out);
    for (const auto& r : data.results)
      write_file_atomic(out / "runs" / r.run_id / "result.json", to_json(r).dump(2) + "\n");
  }
  return print_reports(data, out);
}

}  // namespace

Runner register_bench(CLI::App& root) {
  auto ro = std::make_shared<BenchRunOptions>();
  auto rep = std::make_shared<BenchReportOptions>();
  CLI::App* sub = root.add_subcommand(
      "bench", "Benchmark sweeps (instances x planners x seeds) and their reports (docs/bench.md)");
  sub->require_subcommand(1);
  CLI::App* run =
      sub->add_subcommand("run", "Run a sweep (or one shard of it); resumes a stopped one");
  run->add_option("spec", ro->spec_file, "bench spec file (JSON, docs/bench.md)")
      ->check(CLI::ExistingFile);
  run->add_option("--preset", ro->preset, "built-in spec instead of a file: quick | paper")
      ->check(CLI::IsMember({"quick", "paper"}));
  run->add_option("--instances", ro->instances,
                  "instance files or folders replacing the spec's (presets default: "
                  "$CMG_DATASET_DIR or ../shared/datasets/rotational)");
  run->add_option("--planners", ro->planners,
                  "run only the planners with these labels (ids unchanged; default: all)");
  run->add_option("--shard", ro->shard, "run shard I of N (runs with index % N == I-1)")
      ->capture_default_str();
  run->add_option("--out", ro->out_dir, "sweep folder (default out/bench-<spec name>)");
  run->add_option("--jobs", ro->jobs, "concurrent runs (0 = the spec's \"jobs\")")
      ->capture_default_str();
  run->add_option("--executable", ro->executable, "program run as `<exe> plan ...` for each run")
      ->capture_default_str();
  run->add_option("--kill-after", ro->kill_after,
                  "seconds between the watchdog's SIGTERM and SIGKILL, in [0, 3600]")
      ->capture_default_str();
  run->add_flag("--dry-run", ro->dry_run, "print this shard's run list and commands, run nothing");
  run->add_flag("--no-progress", ro->no_progress, "no progress lines on stderr");
  CLI::App* report =
      sub->add_subcommand("report", "Merge sweep folders (shards) and write the reports");
  report->add_option("dirs", rep->dirs, "sweep folders of one spec (e.g. one per shard)")
      ->required()
      ->check(CLI::ExistingDirectory);
  report->add_option("--out", rep->out_dir,
                     "where to write the merged reports (default: the first folder)");
  return [ro, rep, run, report]() {
    if (run->parsed()) return run_bench(*ro);
    if (report->parsed()) return report_bench(*rep);
    return static_cast<int>(kInputError);
  };
}

}  // namespace cmg::app
