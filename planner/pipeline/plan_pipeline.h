#pragma once
// The plan pipeline: everything `cmg plan` does between loading a problem and writing its files
// (set-up, the search, post-processing and the checks of each path, the retries, strict
// certification, the report). The command line, the Python package and C++ callers all call
// plan(), so a seed gives the same path whichever door it came through.
#include <atomic>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"
#include "planner/pipeline/plan_options.h"
#include "planner/pipeline/plan_postprocess.h"
#include "planner/search/rrt_planner.h"

namespace cmg {

/// What a caller sees while plan() runs. Every call comes from the thread that called plan().
class PlanSink {
 public:
  virtual ~PlanSink() = default;
  /// A line for the user (the command line prints it on stderr), without the newline.
  virtual void message(const std::string& line) { (void)line; }
  /// About once a second during each search.
  virtual void progress(const PlanProgress& progress, const PlannerConfig& config) {
    (void)progress, (void)config;
  }
  /// A search starts (the first, or a retry).
  virtual void search_started() {}
  /// Before the grids are built: the resolved planner configuration.
  virtual void preparing(const PlannerConfig& config) { (void)config; }
  /// The report's settings are known (nothing planned yet): what `config.json` holds.
  virtual void report_started(const nlohmann::json& report) { (void)report; }
};

/// A PlanSink that prints what `cmg plan` prints on stderr: the notes, and the progress line
/// (redrawn in place on a terminal, every 10 s otherwise). With `quiet` only the notes that
/// the command line prints under --quiet too.
class StderrPlanSink : public PlanSink {
 public:
  explicit StderrPlanSink(bool quiet);
  void message(const std::string& line) override;
  void progress(const PlanProgress& progress, const PlannerConfig& config) override;
  void search_started() override;
  /// Ends a progress line drawn in place (a terminal), before other output.
  void finish_line();

 private:
  bool quiet_;
  bool tty_;
  bool line_open_ = false;
  double last_line_ = -100;  ///< elapsed time of the last progress line (each search restarts)
};

/// One run of the pipeline: the kept path, its checks and the report.
struct PlanRun {
  PlanOptions options;   ///< as resolved (strict mode decided)
  PlannerConfig config;  ///< the first search's
  SetupConfig setup;
  /// The problem as planned (strict mode's oracle offset is the kept search's).
  std::shared_ptr<PreparedProblem> prepared;
  PlanResult search;  ///< the kept search: status, message, statistics, tree
  Processed best;     ///< its post-processed path and checks
  bool solved = false;
  bool have_path = false;     ///< a path is written (solved or for inspection)
  bool beyond_delta = false;  ///< valid on the grid, beyond delta by the exact check
  bool uncertified = false;   ///< strict: FCL found a contact on the kept path
  bool interrupted = false;   ///< the stop flag was set at some stage
  double kept_margin = 0.0;   ///< strict: the kept search's margin, normalized
  std::string stem;           ///< output file names: <stem>.path, <stem>.path.json, ...
  /// The sidecar (`<stem>.path.json`) without the output files' names and "times.load_s"; see
  /// write_plan_files.
  nlohmann::json report;

  bool invalid_endpoint() const {
    return search.status == PlanStatus::kInvalidStart || search.status == PlanStatus::kInvalidGoal;
  }
};

/// Runs the pipeline on `problem` (as loaded; `options.problem_file` names it in the report and
/// decides strict mode's default). InputError for bad options. `stop` (may be null) stops the
/// grid builds, the search, the retries and the checks cleanly: the run is then `interrupted`
/// (stopped in a grid build: nothing planned, `prepared` without grids or oracle).
PlanRun plan(Problem problem, const PlanOptions& options, PlanSink* sink = nullptr,
             const std::atomic<bool>* stop = nullptr);

/// `config.json` beside the outputs: the report's "setup" and "parameters".
nlohmann::json plan_config_json(const nlohmann::json& report);

/// The default output folder: out/<stem>-<planner>-s<seed>.
std::filesystem::path default_plan_dir(const std::string& stem, const PlannerConfig& config);

/// Writes `config.json`, `<stem>.path` (when there is a path) and, with options.tree, the
/// explored tree `<stem>.tree` into `dir`, and puts their names into `run.report`
/// ("path_file", "tree_file"). The report itself: write_plan_report.
void write_plan_files(PlanRun& run, const std::filesystem::path& dir);
/// Writes `run.report` as `<stem>.path.json` in `dir` (atomically).
void write_plan_report(const PlanRun& run, const std::filesystem::path& dir);
/// `<stem>.path` in `dir`, absolute.
std::filesystem::path plan_path_file(const PlanRun& run, const std::filesystem::path& dir);

}  // namespace cmg
