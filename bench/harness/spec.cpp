#include "bench/harness/spec.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <set>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/json_integer.h"
#include "models/omplapp_problem.h"

namespace cmg::bench {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

void check_keys(const json& j, const std::vector<std::string>& allowed, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  std::vector<std::string> unknown;
  for (const auto& [k, v] : j.items())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) unknown.push_back(k);
  if (!unknown.empty())
    throw InputError(where + ": unknown key(s) " + join(unknown) + " (allowed: " + join(allowed) +
                     ")");
}

template <class T>
T get(const json& j, const std::string& key, const std::string& where) {
  try {
    return j.at(key).get<T>();
  } catch (const json::exception&) {
    throw InputError(where + ": key \"" + key + "\" has the wrong type (" + j.at(key).dump() + ")");
  }
}

// An integer within [lo, hi] ("jobs": 4294967297 wrapped to 1 and ran one job at a time).
int get_int_in(const json& j, const std::string& key, const std::string& where, int lo, int hi) {
  const std::optional<std::int64_t> x = integer_in(j.at(key), lo, hi);
  if (!x)
    throw InputError(where + ": \"" + key + "\" must be an integer " +
                     (lo == INT_MIN && hi == INT_MAX
                          ? std::string("that fits an int")
                          : "in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]") +
                     ", got " + j.at(key).dump());
  return static_cast<int>(*x);
}

void check_params(const json& params, const std::string& where) {
  if (!params.is_object()) throw InputError(where + ": \"params\" must be an object");
  // The harness sets these itself for every run.
  static const std::vector<std::string> reserved = {"planner", "seed",   "time-limit", "out",
                                                    "threads", "verify", "render",     "help"};
  for (const auto& [k, v] : params.items()) {
    if (k.empty() || k.front() == '-')
      throw InputError(where + ": parameter \"" + k + "\" must be an option name without dashes");
    if (std::find(reserved.begin(), reserved.end(), k) != reserved.end())
      throw InputError(where + ": parameter \"" + k +
                       "\" is set by the harness (reserved: " + join(reserved) + ")");
    if (!(v.is_number() || v.is_string() || v.is_boolean()))
      throw InputError(where + ": parameter \"" + k + "\" must be a number, string or boolean");
  }
}

bool safe_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
}

/// j["seeds"]: a count N (seeds 1..N) or a non-empty list of non-negative integers.
std::vector<std::uint64_t> parse_seeds(const json& j, const std::string& where) {
  const json& seeds = j.at("seeds");
  std::vector<std::uint64_t> out;
  if (seeds.is_number_integer()) {  // a count: seeds 1..N
    // 100000000 was still filling the run list when killed after 60 s.
    const int count = get_int_in(j, "seeds", where + " (a count of seeds)", 1, kMaxSeeds);
    for (int i = 1; i <= count; ++i) out.push_back(static_cast<std::uint64_t>(i));
    return out;
  }
  // nlohmann would cast -1 to 2^64 - 1 and 1.5 to 1: only non-negative integers are seeds.
  if (!seeds.is_array() || seeds.empty() ||
      !std::all_of(seeds.begin(), seeds.end(), is_non_negative_integer))
    throw InputError(where +
                     ": \"seeds\" must be a count >= 1 or a non-empty list of "
                     "non-negative integers, got " +
                     seeds.dump());
  return get<std::vector<std::uint64_t>>(j, "seeds", where);
}

}  // namespace

BenchSpec spec_from_json(const json& j, const fs::path& base_dir) {
  const std::string where = "bench spec";
  check_keys(j,
             {"name", "instances", "planners", "seeds", "time_limit_s", "grace_s",
              "memory_limit_mb", "threads", "jobs", "replay", "params", "problem_time_limits"},
             where);
  BenchSpec s;
  if (j.contains("name")) s.name = get<std::string>(j, "name", where);
  if (!j.contains("instances") || !j.contains("planners"))
    throw InputError(where + ": \"instances\" and \"planners\" are required");
  for (const auto& p : get<std::vector<std::string>>(j, "instances", where)) {
    const fs::path path(p);
    s.instances.push_back(
        (path.is_absolute() ? path : base_dir / path).lexically_normal().string());
  }
  const json& planners = j.at("planners");
  if (!planners.is_array()) throw InputError(where + ": \"planners\" must be an array");
  for (std::size_t i = 0; i < planners.size(); ++i) {
    const std::string w = where + ": planners[" + std::to_string(i) + "]";
    const json& p = planners[i];
    if (p.is_string()) {
      s.planners.push_back({p.get<std::string>(), p.get<std::string>(), json::object()});
      continue;
    }
    check_keys(p, {"label", "planner", "params", "seeds"}, w);
    if (!p.contains("planner")) throw InputError(w + ": \"planner\" is required");
    PlannerEntry e;
    e.planner = get<std::string>(p, "planner", w);
    e.label = p.contains("label") ? get<std::string>(p, "label", w) : e.planner;
    if (p.contains("params")) e.params = p.at("params");
    if (p.contains("seeds")) e.seeds = parse_seeds(p, w);
    s.planners.push_back(std::move(e));
  }
  if (j.contains("seeds")) s.seeds = parse_seeds(j, where);
  if (j.contains("time_limit_s")) {
    s.time_limit_s = get<double>(j, "time_limit_s", where);
    s.time_limit_given = true;
  }
  if (j.contains("problem_time_limits")) {  // as resolve() found them (a sweep's spec.json)
    s.problem_time_limits = get<std::map<std::string, double>>(j, "problem_time_limits", where);
    for (const auto& [instance, limit] : s.problem_time_limits)
      if (!(limit > 0 && limit <= 1e7))
        throw InputError(where + ": problem_time_limits[\"" + instance +
                         "\"] must be in (0, 1e7] seconds");
  }
  if (j.contains("grace_s")) s.grace_s = get<double>(j, "grace_s", where);
  if (j.contains("memory_limit_mb")) s.memory_limit_mb = get<double>(j, "memory_limit_mb", where);
  // Integers that fit; validate() checks their ranges.
  if (j.contains("threads")) s.threads = get_int_in(j, "threads", where, INT_MIN, INT_MAX);
  if (j.contains("jobs")) s.jobs = get_int_in(j, "jobs", where, INT_MIN, INT_MAX);
  if (j.contains("replay")) s.replay = get<bool>(j, "replay", where);
  if (j.contains("params")) s.params = j.at("params");
  validate(s, {});
  return s;
}

BenchSpec load_spec(const fs::path& file) {
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw InputError(file.string() + ": not valid JSON: " + e.what());
  }
  try {
    return spec_from_json(j, fs::absolute(file).parent_path());
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
}

double BenchSpec::time_limit_for(const std::string& instance) const {
  const auto it = problem_time_limits.find(instance);
  return it == problem_time_limits.end() ? time_limit_s : it->second;
}

json to_json(const BenchSpec& s) {
  json planners = json::array();
  for (const auto& p : s.planners) {
    planners.push_back({{"label", p.label}, {"planner", p.planner}, {"params", p.params}});
    // Only when given, so that the hash of every other sweep stays what it was.
    if (!p.seeds.empty()) planners.back()["seeds"] = p.seeds;
  }
  json j = {{"name", s.name},
            {"instances", s.instances},
            {"planners", planners},
            {"seeds", s.seeds},
            {"time_limit_s", s.time_limit_s},
            {"grace_s", s.grace_s},
            {"memory_limit_mb", s.memory_limit_mb},
            {"threads", s.threads},
            {"jobs", s.jobs},
            {"replay", s.replay},
            {"params", s.params}};
  // Only when there are any, so that the hash of every other sweep stays what it was.
  if (!s.problem_time_limits.empty()) j["problem_time_limits"] = s.problem_time_limits;
  return j;
}

std::vector<std::string> preset_names() {
  return {"quick", "paper"};
}

BenchSpec preset(const std::string& name, const fs::path& dataset_dir) {
  BenchSpec s;
  s.name = name;
  s.instances = {dataset_dir.string()};
  for (const char* p : {"cmg", "trrrt", "rrt", "RRTConnect", "BKPIECE1", "PRMstar", "BITstar"})
    s.planners.push_back({p, p, json::object()});
  // The sampler's ablation: cmg's extension with uniform samples.
  s.planners.insert(s.planners.begin() + 1, {"cmg-uniform", "cmg", json{{"sampler", "uniform"}}});
  // The paper's running time includes the SDF grid construction: build it in every run.
  s.params = {{"no-cache", true}};
  s.time_limit_given = true;
  if (name == "quick") {
    // 10 instances x 8 planners x 2 seeds = 160 runs of at most 20 s search + ~1.5 s set-up,
    // 2 at a time: 160 * 21.5 / 2 = 1720 s ~ 29 min when nothing solves early (docs/bench.md).
    s.seeds = {1, 2};
    s.time_limit_s = 20;
    s.grace_s = 40;
    s.memory_limit_mb = 4096;
    s.threads = 1;
    s.jobs = 2;
  } else if (name == "paper") {
    // The paper's protocol: 10 runs per instance and planner, 4 hours each.
    s.seeds.clear();
    for (std::uint64_t i = 1; i <= 10; ++i) s.seeds.push_back(i);
    s.time_limit_s = 4 * 3600;
    s.grace_s = 600;
    s.memory_limit_mb = 8192;
    s.threads = 1;
    s.jobs = 2;
  } else {
    throw InputError("unknown preset \"" + name + "\" (presets: " + join(preset_names()) + ")");
  }
  return s;
}

std::string instance_name(const fs::path& instance) {
  std::string raw = instance.filename() == "instance.json"
                        ? instance.parent_path().filename().string()
                        : instance.stem().string();
  for (char& c : raw)
    if (!safe_char(c)) c = '_';
  return raw.empty() ? "instance" : raw;
}

BenchSpec resolve(const BenchSpec& spec) {
  BenchSpec r = spec;
  r.instances.clear();
  for (const auto& given : spec.instances) {
    const fs::path p = fs::absolute(given).lexically_normal();
    if (fs::is_regular_file(p)) {
      r.instances.push_back(p.string());
      continue;
    }
    if (!fs::is_directory(p)) throw InputError("instance " + given + " does not exist");
    if (fs::is_regular_file(p / "instance.json")) {
      r.instances.push_back((p / "instance.json").string());
      continue;
    }
    std::vector<fs::path> found;
    for (const auto& e : fs::directory_iterator(p)) {
      if (e.is_directory() && fs::is_regular_file(e.path() / "instance.json"))
        found.push_back(e.path() / "instance.json");
      else if (e.is_regular_file() &&
               (e.path().extension() == ".json" || is_omplapp_problem_file(e.path())))
        found.push_back(e.path());
    }
    std::sort(found.begin(), found.end());
    if (found.empty())
      throw InputError("folder " + given +
                       " holds no instance (no instance.json, no *.json, no *.cfg)");
    for (const auto& f : found) r.instances.push_back(f.string());
  }
  r.problem_time_limits.clear();
  if (!r.time_limit_given)
    for (const auto& i : r.instances)
      if (is_omplapp_problem_file(i))
        if (const auto limit = parse_omplapp_config(read_file(i), i).time_limit)
          r.problem_time_limits[i] = *limit;
  std::set<std::string> names;
  for (const auto& i : r.instances)
    if (!names.insert(instance_name(i)).second)
      throw InputError("two instances are both named \"" + instance_name(i) + "\" (" + i +
                       "); rename one: the name identifies the experiment in the reports");
  return r;
}

void validate(const BenchSpec& s, const std::vector<std::string>& known) {
  const std::string where = "bench spec";
  if (s.instances.empty()) throw InputError(where + ": \"instances\" is empty");
  if (s.planners.empty()) throw InputError(where + ": \"planners\" is empty");
  if (s.seeds.empty()) throw InputError(where + ": \"seeds\" is empty");
  if (std::set<std::uint64_t>(s.seeds.begin(), s.seeds.end()).size() != s.seeds.size())
    throw InputError(where + ": \"seeds\" has duplicates");
  auto positive = [&](double v, const char* key) {
    if (!(v > 0) || !std::isfinite(v))
      throw InputError(where + ": \"" + key + "\" must be a positive number, got " +
                       std::to_string(v));
  };
  positive(s.time_limit_s, "time_limit_s");
  positive(s.memory_limit_mb, "memory_limit_mb");
  // The plan's own limit; and no cap that crashes the child (1 MB and 1e300 MB: SIGSEGV). At 200 MB
  // its libraries still fail to map, which the run records as outcome "memory".
  if (!(s.time_limit_s <= 1e7)) throw InputError(where + ": \"time_limit_s\" must be at most 1e7");
  if (!(s.memory_limit_mb >= 200 && s.memory_limit_mb <= 1e8))
    throw InputError(where + ": \"memory_limit_mb\" must be in [200, 1e8], got " +
                     std::to_string(s.memory_limit_mb));
  if (!(s.grace_s >= 0 && s.grace_s <= 1e7))
    throw InputError(where + ": \"grace_s\" must be in [0, 1e7]");
  if (s.seeds.size() > static_cast<std::size_t>(kMaxSeeds))
    throw InputError(where + ": \"seeds\" lists more than " + std::to_string(kMaxSeeds));
  if (s.threads < 0 || s.threads > 1024)
    throw InputError(where + ": \"threads\" must be in [0, 1024] (0 = all cores)");
  if (s.jobs < 1 || s.jobs > 1024) throw InputError(where + ": \"jobs\" must be in [1, 1024]");
  check_params(s.params, where);
  std::set<std::string> labels;
  for (const auto& p : s.planners) {
    const std::string w = where + ": planner \"" + p.label + "\"";
    if (p.seeds.size() > static_cast<std::size_t>(kMaxSeeds))
      throw InputError(w + ": \"seeds\" lists more than " + std::to_string(kMaxSeeds));
    if (p.label.empty() || !std::all_of(p.label.begin(), p.label.end(), safe_char))
      throw InputError(w + ": a label must be non-empty and use only [A-Za-z0-9_.-]");
    if (!labels.insert(p.label).second) throw InputError(w + ": duplicate label");
    check_params(p.params, w);
    if (!known.empty() && std::find(known.begin(), known.end(), p.planner) == known.end())
      throw InputError(w + ": unknown planner \"" + p.planner + "\" (known: " + join(known) + ")");
  }
}

std::vector<std::string> plan_arguments(const json& params) {
  std::vector<std::string> args;
  for (const auto& [k, v] : params.items()) {  // sorted by key (nlohmann::json object)
    // "--key=value" suits both kinds of boolean option: a flag (`--no-tangent-cone`) and one
    // that takes a value (`--lazy-edges true`); false must reach the latter, whose default may
    // be true (`--reverse-contacts`).
    if (v.is_boolean()) {
      args.push_back("--" + k + (v.get<bool>() ? "=true" : "=false"));
      continue;
    }
    args.push_back("--" + k);
    args.push_back(v.is_string() ? v.get<std::string>() : v.dump());
  }
  return args;
}

std::string hash_hex(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string spec_hash(const BenchSpec& spec) {
  json j = to_json(spec);
  j.erase("jobs");
  return hash_hex(j.dump());
}

}  // namespace cmg::bench
