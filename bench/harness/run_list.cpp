#include "bench/harness/run_list.h"

#include <algorithm>
#include <cctype>

#include "models/error.h"

namespace cmg::bench {

using nlohmann::json;

json run_parameters(const Run& run, const BenchSpec& spec) {
  return {{"instance", run.instance}, {"label", run.label},
          {"planner", run.planner},   {"seed", run.seed},
          {"params", run.params},     {"time_limit_s", run.time_limit_s},
          {"grace_s", spec.grace_s},  {"memory_limit_mb", spec.memory_limit_mb},
          {"threads", spec.threads},  {"replay", spec.replay}};
}

std::vector<Run> make_run_list(const BenchSpec& spec) {
  std::vector<Run> runs;
  for (const auto& instance : spec.instances) {
    for (const auto& p : spec.planners) {
      for (const std::uint64_t seed : spec.seeds_of(p)) {
        Run r;
        r.index = runs.size();
        r.instance = instance;
        r.instance_name = instance_name(instance);
        r.label = p.label;
        r.planner = p.planner;
        r.seed = seed;
        r.time_limit_s = spec.time_limit_for(instance);
        r.params = spec.params;
        for (const auto& [k, v] : p.params.items()) r.params[k] = v;
        r.hash = hash_hex(run_parameters(r, spec).dump());
        r.id = r.instance_name + "." + r.label + ".s" + std::to_string(seed) + "." +
               r.hash.substr(0, 8);
        runs.push_back(std::move(r));
      }
    }
  }
  return runs;
}

Shard parse_shard(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return InputError("--shard \"" + text + "\": " + why + " (expected I/N with 1 <= I <= N)");
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) throw bad("no I/N");
  auto number = [&](const std::string& s) {
    if (s.size() > 6 || !std::all_of(s.begin(), s.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c));
        }))
      throw bad("\"" + s + "\" is not a positive integer");
    return std::stoi(s);
  };
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.count < 1) throw bad("N must be >= 1");
  if (s.index < 1 || s.index > s.count) throw bad("I must be in [1, N]");
  return s;
}

std::vector<Run> select_shard(const std::vector<Run>& runs, const Shard& shard) {
  std::vector<Run> out;
  for (const auto& r : runs)
    if (r.index % static_cast<std::size_t>(shard.count) ==
        static_cast<std::size_t>(shard.index - 1))
      out.push_back(r);
  return out;
}

std::vector<std::string> plan_command(const Run& run, const BenchSpec& spec,
                                      const std::string& executable,
                                      const std::filesystem::path& run_dir) {
  auto num = [](double v) { return json(v).dump(); };
  std::vector<std::string> argv = {executable,
                                   "plan",
                                   run.instance,
                                   "--planner",
                                   run.planner,
                                   "--seed",
                                   std::to_string(run.seed),
                                   "--time-limit",
                                   num(run.time_limit_s),
                                   "--threads",
                                   std::to_string(spec.threads),
                                   "--out",
                                   run_dir.string()};
  if (spec.replay) argv.push_back("--verify");
  for (auto& a : plan_arguments(run.params)) argv.push_back(std::move(a));
  return argv;
}

}  // namespace cmg::bench
