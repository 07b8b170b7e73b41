#pragma once
// One run's result record (<sweep>/runs/<run-id>/result.json): what `cmg plan` reported plus how
// its process ended; and loading (merging) the results of one or more sweep folders.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "bench/harness/run_list.h"
#include "bench/harness/spec.h"

namespace cmg::bench {

/// How the child process ended.
struct ProcessOutcome {
  int exit_code = -1;      ///< -1 when killed by a signal
  int signal = 0;          ///< terminating signal, 0 if it exited
  bool timed_out = false;  ///< the watchdog stopped it
  double wall_s = 0.0;
  double cpu_s = 0.0;  ///< user + system time of the run's process tree
  double max_rss_mb = 0.0;
};

/// ok (exit 0) | failed (ran, not solved or replay failed) | crashed (signal, or no report) |
/// timeout (watchdog) | memory (allocation failed under the cap) | input-error (exit 2) |
/// interrupted (exit 130 without the watchdog; redone on resume).
std::vector<std::string> outcome_names();

struct RunResult {
  std::string run_id, run_hash, instance, instance_name, label, planner;
  std::size_t index = 0;
  std::uint64_t seed = 0;
  std::string outcome;
  int exit_code = -1, signal = 0;
  double wall_s = 0, max_rss_mb = 0;
  bool solved = false;
  std::string status = "no report";
  int status_code = 0;  ///< OMPL PlannerStatus value (7 = crash, 4 = timeout when killed)
  std::string message;
  std::optional<double> time_s;  ///< planning time (refine + search)
  /// CPU seconds of the run (user + system); cpu_s / (wall_s x threads) near 1 means the run had
  /// its cores to itself, well below 1 that the machine was oversubscribed and times are inflated.
  std::optional<double> cpu_s;
  std::optional<double> load_s, sdf_s, refine_s, search_s, postprocess_s, total_s;
  std::optional<std::uint64_t> iterations, nodes, boxes, oracle_queries;
  std::optional<double> path_length, path_length_translation, max_penetration;
  std::optional<double> exact_max_penetration;  ///< plan report's exact_check (input units)
  std::optional<bool> revalidation_valid;
  std::optional<std::string> replay_verdict;  ///< when replay was requested and ran
  std::string started_at, finished_at;
  std::string host;  ///< machine that ran it (shards may run on several)
};

nlohmann::json to_json(const RunResult& r);
RunResult result_from_json(const nlohmann::json& j);

/// Builds the record of a finished run from its process outcome and the plan report it wrote
/// (the `*.path.json` in `run_dir`, if any) and its stderr log.
RunResult make_result(const Run& run, const ProcessOutcome& p, const std::filesystem::path& run_dir,
                      const std::string& started_at);

/// result.json of a run folder, if present and readable.
std::optional<RunResult> read_result(const std::filesystem::path& run_dir);

/// Every result of one sweep, or the union of several (shards) with the same spec hash.
struct SweepData {
  BenchSpec spec;  ///< resolved
  std::string spec_hash;
  std::vector<RunResult> results;  ///< in run-list order, one per run id
  std::size_t expected = 0;        ///< runs in the full list
  double collect_seconds = 0;      ///< sum of wall times
};
/// Throws InputError when a folder is not a sweep or the folders hold different sweeps.
SweepData load_sweeps(const std::vector<std::filesystem::path>& dirs);

/// The resolved spec file of a sweep folder.
std::filesystem::path spec_file(const std::filesystem::path& sweep_dir);
/// This machine's host name (one token).
std::string host_name();
/// ISO-8601 UTC time with milliseconds.
std::string now_iso();

}  // namespace cmg::bench
