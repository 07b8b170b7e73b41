// OMPL benchmark log writer (format: reference/model-codebases.md section 9, as read by
// ompl_benchmark_statistics 1.5). One log per instance: OMPL writes one Experiment per problem.
#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "bench/harness/report.h"

namespace cmg::bench {
namespace {

using Property = std::pair<std::string, std::string>;  // "<name> <TYPE>", value

template <class T>
std::string num(const std::optional<T>& v) {
  return v ? nlohmann::json(*v).dump() : std::string();
}
std::string num(double v) {
  return nlohmann::json(v).dump();
}
std::string boolean(const std::optional<bool>& v) {
  return v ? (*v ? "1" : "0") : "";
}

int outcome_value(const std::string& outcome) {
  const auto names = outcome_names();
  return static_cast<int>(std::find(names.begin(), names.end(), outcome) - names.begin());
}

/// Our run properties; sorted by name below, as OMPL writes them.
std::vector<Property> run_properties(const RunResult& r, bool replay) {
  std::vector<Property> p = {
      {"approximate solution BOOLEAN", r.status_code == 5 ? "1" : "0"},
      {"correct solution BOOLEAN", boolean(r.revalidation_valid)},
      {"exact max penetration REAL", num(r.exact_max_penetration)},
      {"graph states INTEGER", num(r.nodes)},
      {"iterations INTEGER", num(r.iterations)},
      {"load time REAL", num(r.load_s)},
      {"max penetration REAL", num(r.max_penetration)},
      {"memory REAL", num(r.max_rss_mb)},
      {"oracle calls INTEGER", num(r.oracle_queries)},
      {"outcome ENUM", std::to_string(outcome_value(r.outcome))},
      {"postprocess time REAL", num(r.postprocess_s)},
      {"refine time REAL", num(r.refine_s)},
      {"sdf time REAL", num(r.sdf_s)},
      {"search time REAL", num(r.search_s)},
      {"seed INTEGER", std::to_string(r.seed)},
      {"solution length REAL", num(r.path_length)},
      {"solution translation length REAL", num(r.path_length_translation)},
      {"solved BOOLEAN", r.solved ? "1" : "0"},
      {"status ENUM", std::to_string(r.status_code)},
      {"subdivision boxes INTEGER", num(r.boxes)},
      {"time REAL", r.time_s ? num(r.time_s) : num(r.wall_s)},
      {"wall time REAL", num(r.wall_s)},
  };
  if (replay)
    p.push_back(
        {"replay ok BOOLEAN", r.replay_verdict ? (*r.replay_verdict == "pass" ? "1" : "0") : ""});
  std::sort(p.begin(), p.end());
  return p;
}

/// "2026-12-13T12:59:29.123Z" -> "2026-12-13 12:59:29" (OMPL writes "%F %T").
std::string ompl_date(const std::string& iso) {
  if (iso.size() < 19) return iso.empty() ? "unknown" : iso;
  std::string d = iso.substr(0, 19);
  d[10] = ' ';
  return d;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  int cpus = 0;
  std::string model;
  while (std::getline(in, line)) {
    if (line.starts_with("processor")) ++cpus;
    if (model.empty() && line.starts_with("model name")) model = line.substr(line.find(':') + 2);
  }
  return "CPU(s): " + std::to_string(cpus) + "\nModel name: " + model + "\n";
}

}  // namespace

std::string ompl_log(const SweepData& d, const std::string& instance) {
  std::vector<const RunResult*> runs;
  for (const auto& r : d.results)
    if (r.instance_name == instance) runs.push_back(&r);
  std::set<std::string> hosts;
  std::string first_start, instance_file;
  double seconds = 0;
  for (const auto* r : runs) {
    hosts.insert(r->host.empty() ? "unknown" : r->host);
    if (first_start.empty() || r->started_at < first_start) first_start = r->started_at;
    seconds += r->wall_s;
    instance_file = r->instance;
  }
  for (const auto& f : d.spec.instances)
    if (instance_name(f) == instance) instance_file = f;
  const BenchSpec& s = d.spec;
  std::ostringstream o;
  o << "cmg version 0.1.0\n";
  o << "Experiment " << instance << "\n";
  o << "4 experiment properties\n";
  o << "grace REAL = " << num(s.grace_s) << "\n";
  o << "replay BOOLEAN = " << (s.replay ? 1 : 0) << "\n";
  o << "seeds INTEGER = " << s.most_seeds() << "\n";
  o << "threads per run INTEGER = " << s.threads << "\n";
  o << "Running on "
    << (hosts.size() == 1 ? *hosts.begin()
        : hosts.empty()   ? "unknown"
                          : "several_hosts")
    << "\n";
  o << "Starting at " << ompl_date(first_start) << "\n";
  o << "<<<|\n";
  o << "cmg bench sweep \"" << s.name << "\" (spec hash " << d.spec_hash << ")\n";
  o << "instance " << instance_file << "\n";
  o << "hosts";
  for (const auto& h : hosts) o << " " << h;
  o << "\n|>>>\n";
  o << "<<<|\n" << cpu_model() << "|>>>\n";
  o << s.seeds.front() << " is the random seed\n";
  o << num(s.time_limit_for(instance_file)) << " seconds per run\n";
  o << num(s.memory_limit_mb) << " MB per run\n";
  o << s.most_seeds() << " runs per planner\n";
  o << num(seconds) << " seconds spent to collect the data\n";
  o << "2 enum types\n";
  o << "status|Unknown status|Invalid start|Invalid goal|Unrecognized goal type|Timeout|"
       "Approximate solution|Exact solution|Crash|Unknown status|Unknown status\n";
  o << "outcome";
  for (const auto& n : outcome_names()) o << "|" << n;
  o << "\n";
  o << s.planners.size() << " planners\n";
  for (const auto& p : s.planners) {
    o << p.label << "\n";
    nlohmann::json params = s.params;
    for (const auto& [k, v] : p.params.items()) params[k] = v;
    o << "2 common properties\n";
    o << "params = " << params.dump() << "\n";
    o << "planner = " << p.planner << "\n";
    std::vector<const RunResult*> mine;
    for (const auto* r : runs)
      if (r->label == p.label) mine.push_back(r);
    const auto names = run_properties(RunResult{}, s.replay);
    o << names.size() << " properties for each run\n";
    for (const auto& [name, value] : names) o << name << "\n";
    o << mine.size() << " runs\n";
    for (const auto* r : mine) {
      for (const auto& [name, value] : run_properties(*r, s.replay)) o << value << "; ";
      o << "\n";
    }
    o << ".\n";
  }
  return o.str();
}

}  // namespace cmg::bench
