#pragma once
// Runs a sweep: one child process per run (`cmg plan ...`), each in its own process group with a
// memory cap (RLIMIT_AS) and a wall-clock watchdog (time limit + grace, then SIGTERM, then
// SIGKILL), at most `jobs` at a time. Finished runs (result.json with the same run hash) are
// skipped, so an interrupted sweep resumes where it stopped.
#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/harness/results.h"
#include "bench/harness/run_list.h"
#include "bench/harness/spec.h"

namespace cmg::bench {

struct RunnerOptions {
  std::string executable;         ///< the `cmg` binary (or a stand-in) run as `<exe> plan ...`
  std::filesystem::path out_dir;  ///< the sweep folder
  int jobs = 1;                   ///< concurrent runs
  double kill_after_s = 5.0;      ///< SIGTERM -> SIGKILL delay
  bool progress = true;           ///< progress lines on stderr
  const std::atomic<bool>* interrupt = nullptr;  ///< stop: kill running children, keep the rest
};

struct SweepSummary {
  std::size_t selected = 0;  ///< runs of this shard
  std::size_t skipped = 0;   ///< already finished (resume)
  std::size_t executed = 0;  ///< finished now
  std::size_t solved = 0;    ///< of the executed ones
  bool interrupted = false;  ///< stopped by `interrupt`; unfinished runs have no result.json
};

/// Writes the resolved spec (spec.json) into out_dir, refusing a folder that holds another sweep.
void prepare_sweep_dir(const BenchSpec& resolved, const std::filesystem::path& out_dir);

/// Runs `runs` (a shard of make_run_list(spec)); results go to out_dir/runs/<run-id>/.
SweepSummary run_sweep(const BenchSpec& spec, const std::vector<Run>& runs,
                       const RunnerOptions& options);

}  // namespace cmg::bench
