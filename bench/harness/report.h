#pragma once
// Reports of a sweep (or of merged shards): OMPL benchmark logs (one per instance = experiment,
// readable by ompl_benchmark_statistics / Planner Arena), a Markdown report in the style of the
// paper's Table 1 plus per-instance tables, and a CSV of every run.
#include <filesystem>
#include <string>
#include <vector>

#include "bench/harness/results.h"

namespace cmg::bench {

/// The OMPL benchmark log of one instance (docs/bench.md lists the fields).
std::string ompl_log(const SweepData& data, const std::string& instance_name);
std::string markdown_report(const SweepData& data);
std::string csv_report(const SweepData& data);

struct ReportFiles {
  std::filesystem::path markdown, csv;
  std::vector<std::filesystem::path> ompl_logs;
};
/// Writes report.md, runs.csv and ompl/<instance>.log into out_dir (atomically).
ReportFiles write_reports(const SweepData& data, const std::filesystem::path& out_dir);

/// Instance names in run-list order.
std::vector<std::string> instance_names(const SweepData& data);

}  // namespace cmg::bench
