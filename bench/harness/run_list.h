#pragma once
// The deterministic run list of a sweep (a pure function of the resolved spec), shard selection
// and the command line of one run.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/harness/spec.h"

namespace cmg::bench {

struct Run {
  std::size_t index = 0;  ///< position in the full run list
  std::string id;         ///< <instance>.<label>.s<seed>.<hash8>
  std::string hash;       ///< 16 hex digits of the resolved run parameters
  std::string instance;   ///< absolute file
  std::string instance_name;
  std::string label;
  std::string planner;
  std::uint64_t seed = 1;
  double time_limit_s = 60;  ///< BenchSpec::time_limit_for(instance)
  nlohmann::json params = nlohmann::json::object();  ///< spec params merged with planner params
};

/// Instances in the order given (folders expanded, sorted), then planners in spec order, then
/// seeds in spec order. `spec` must be resolved (no file system access here).
std::vector<Run> make_run_list(const BenchSpec& spec);

/// Shard I of N (1-based), "I/N".
struct Shard {
  int index = 1;
  int count = 1;
};
/// Throws InputError for anything but "I/N" with 1 <= I <= N.
Shard parse_shard(const std::string& text);
/// The runs with index % N == I - 1.
std::vector<Run> select_shard(const std::vector<Run>& runs, const Shard& shard);

/// The resolved parameters of one run (what its hash covers), also written as run.json.
nlohmann::json run_parameters(const Run& run, const BenchSpec& spec);

/// argv of the child: <exe> plan <instance> --planner P --seed S --time-limit T --threads N
/// --out <run dir> [--verify] [overrides...].
std::vector<std::string> plan_command(const Run& run, const BenchSpec& spec,
                                      const std::string& executable,
                                      const std::filesystem::path& run_dir);

}  // namespace cmg::bench
