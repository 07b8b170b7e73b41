#pragma once
// A benchmark sweep specification: instances x planners (with parameter overrides) x seeds, plus
// the per-run limits. Read from JSON with strict keys, or built from a preset (quick, paper).
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace cmg::bench {

/// One planner configuration of a sweep. `params` are `cmg plan` options without the leading
/// dashes: {"eta": 0.02, "max-iterations": 500, "no-tangent-cone": true}.
struct PlannerEntry {
  std::string label;    ///< unique within the sweep; default: the planner name
  std::string planner;  ///< any name `cmg plan --planner` accepts
  nlohmann::json params = nlohmann::json::object();
  /// Seeds of this planner's runs; empty: the spec's. Lets a sweep give an expensive baseline
  /// fewer seeds than the planner it is compared with.
  std::vector<std::uint64_t> seeds = {};
};

/// The most seeds a spec may give (a count or a list).
inline constexpr int kMaxSeeds = 100000;

struct BenchSpec {
  std::string name = "sweep";
  std::vector<std::string> instances;  ///< files or folders (resolved: files only, absolute)
  std::vector<PlannerEntry> planners;
  std::vector<std::uint64_t> seeds{1};
  double time_limit_s = 60.0;     ///< `plan --time-limit` (search, refine included)
  bool time_limit_given = false;  ///< the spec or preset sets time_limit_s (not written out)
  /// OMPL.app problem files among the instances and their [benchmark] time_limit, the time limit
  /// of their runs when the spec gives none (filled by resolve(); written to spec.json).
  std::map<std::string, double> problem_time_limits;
  double grace_s = 60.0;          ///< watchdog = time limit + grace (load, SDF, post-processing)
  double memory_limit_mb = 4096;  ///< RLIMIT_AS of each run
  int threads = 1;                ///< `plan --threads` of each run
  int jobs = 1;                   ///< concurrent runs
  bool replay = false;            ///< `plan --verify` (MuJoCo replay + FCL verdict)
  nlohmann::json params = nlohmann::json::object();  ///< overrides for every planner

  /// The time limit of the runs on `instance`: its problem file's, else time_limit_s.
  double time_limit_for(const std::string& instance) const;
  /// The seeds of a planner's runs: its own, or the spec's.
  const std::vector<std::uint64_t>& seeds_of(const PlannerEntry& p) const {
    return p.seeds.empty() ? seeds : p.seeds;
  }
  /// The most seeds any planner runs (the OMPL log's "runs per planner").
  std::size_t most_seeds() const {
    std::size_t n = 0;
    for (const auto& p : planners) n = std::max(n, seeds_of(p).size());
    return planners.empty() ? seeds.size() : n;
  }
};

/// Strict parse: unknown keys, wrong types and impossible values throw InputError naming the key
/// (and listing the allowed ones). Relative instance paths are taken relative to `base_dir`.
BenchSpec spec_from_json(const nlohmann::json& j, const std::filesystem::path& base_dir);
BenchSpec load_spec(const std::filesystem::path& file);
nlohmann::json to_json(const BenchSpec& spec);

/// Built-in presets; `dataset_dir` holds the instances (a folder of instance folders).
std::vector<std::string> preset_names();
BenchSpec preset(const std::string& name, const std::filesystem::path& dataset_dir);

/// Expands folders (their instance.json, else their sorted *.json and *.cfg files and sub-folders
/// holding an instance.json) and checks that every file exists. Throws InputError for missing
/// paths, empty folders and two instances with the same name. Without a spec time limit, reads
/// the [benchmark] time_limit of the OMPL.app problem files (problem_time_limits).
BenchSpec resolve(const BenchSpec& spec);

/// Checks planner names against `known` and parameter keys the harness sets itself.
void validate(const BenchSpec& spec, const std::vector<std::string>& known_planners);

/// Readable instance name: the folder of an instance.json, else the file stem, as [A-Za-z0-9_.-].
std::string instance_name(const std::filesystem::path& instance);

/// `cmg plan` arguments from overrides: numbers/strings -> "--key value", booleans ->
/// "--key=true" / "--key=false".
std::vector<std::string> plan_arguments(const nlohmann::json& params);

/// 16 hex digits (FNV-1a 64) of a string; used for run ids and the spec hash.
std::string hash_hex(const std::string& text);
/// Hash of everything that changes results (not `jobs`).
std::string spec_hash(const BenchSpec& spec);

}  // namespace cmg::bench
