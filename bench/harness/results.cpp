#include "bench/harness/results.h"

#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>

#include "models/atomic_file.h"
#include "models/error.h"

namespace cmg::bench {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

template <class T>
json opt(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

template <class T>
void read_opt(const json& j, const char* key, std::optional<T>& out) {
  if (j.contains(key) && !j.at(key).is_null()) out = j.at(key).get<T>();
}

/// The last `n` bytes of a file (empty if missing).
std::string tail(const fs::path& f, std::size_t n) {
  std::ifstream in(f, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  const std::size_t start = size > n ? size - n : 0;
  in.seekg(static_cast<std::streamoff>(start));
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string last_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  const auto nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

std::optional<json> plan_report(const fs::path& run_dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(run_dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() > 10 && name.ends_with(".path.json")) {
      try {
        return json::parse(read_file(e.path()));
      } catch (const std::exception&) {
        return std::nullopt;  // a torn or corrupt report counts as no report
      }
    }
  }
  return std::nullopt;
}

/// "times" and "counts": the same keys in the plan report and in our result record.
void read_times_and_counts(const json& j, RunResult& r) {
  if (j.contains("times") && j["times"].is_object()) {
    const json& t = j["times"];
    read_opt(t, "load_s", r.load_s);
    read_opt(t, "sdf_s", r.sdf_s);
    read_opt(t, "refine_s", r.refine_s);
    read_opt(t, "search_s", r.search_s);
    read_opt(t, "postprocess_s", r.postprocess_s);
    read_opt(t, "total_s", r.total_s);
  }
  if (j.contains("counts") && j["counts"].is_object()) {
    const json& c = j["counts"];
    read_opt(c, "iterations", r.iterations);
    read_opt(c, "nodes", r.nodes);
    read_opt(c, "boxes", r.boxes);
    read_opt(c, "oracle_queries", r.oracle_queries);
  }
}

void fill_from_report(RunResult& r, const json& rep) {
  r.solved = rep.value("solved", false);
  r.status = rep.value("status", std::string("unknown"));
  r.status_code = rep.value("status_code", 0);
  r.message = rep.value("message", std::string());
  read_opt(rep, "planning_time_s", r.time_s);
  read_opt(rep, "max_penetration", r.max_penetration);
  if (rep.contains("exact_check") && rep["exact_check"].is_object())
    read_opt(rep["exact_check"], "max_penetration", r.exact_max_penetration);
  read_times_and_counts(rep, r);
  if (rep.contains("path") && rep["path"].is_object()) {
    read_opt(rep["path"], "length_chart_normalized", r.path_length);
    read_opt(rep["path"], "length_translation", r.path_length_translation);
  }
  if (rep.contains("revalidation") && rep["revalidation"].is_object())
    read_opt(rep["revalidation"], "valid", r.revalidation_valid);
  if (rep.contains("verification") && rep["verification"].is_object())
    read_opt(rep["verification"], "verdict", r.replay_verdict);
}

}  // namespace

std::vector<std::string> outcome_names() {
  return {"ok", "failed", "crashed", "timeout", "memory", "input-error", "interrupted"};
}

json to_json(const RunResult& r) {
  return {{"format", "cmg-bench-run-1"},
          {"run_id", r.run_id},
          {"run_hash", r.run_hash},
          {"index", r.index},
          {"instance", r.instance},
          {"instance_name", r.instance_name},
          {"label", r.label},
          {"planner", r.planner},
          {"seed", r.seed},
          {"outcome", r.outcome},
          {"exit_code", r.exit_code},
          {"signal", r.signal},
          {"wall_s", r.wall_s},
          {"max_rss_mb", r.max_rss_mb},
          {"solved", r.solved},
          {"status", r.status},
          {"status_code", r.status_code},
          {"message", r.message},
          {"time_s", opt(r.time_s)},
          {"cpu_s", opt(r.cpu_s)},
          {"times",
           {{"load_s", opt(r.load_s)},
            {"sdf_s", opt(r.sdf_s)},
            {"refine_s", opt(r.refine_s)},
            {"search_s", opt(r.search_s)},
            {"postprocess_s", opt(r.postprocess_s)},
            {"total_s", opt(r.total_s)}}},
          {"counts",
           {{"iterations", opt(r.iterations)},
            {"nodes", opt(r.nodes)},
            {"boxes", opt(r.boxes)},
            {"oracle_queries", opt(r.oracle_queries)}}},
          {"path_length", opt(r.path_length)},
          {"path_length_translation", opt(r.path_length_translation)},
          {"max_penetration", opt(r.max_penetration)},
          {"exact_max_penetration", opt(r.exact_max_penetration)},
          {"revalidation_valid", opt(r.revalidation_valid)},
          {"replay_verdict", opt(r.replay_verdict)},
          {"started_at", r.started_at},
          {"finished_at", r.finished_at},
          {"host", r.host}};
}

RunResult result_from_json(const json& j) {
  RunResult r;
  r.run_id = j.at("run_id").get<std::string>();
  r.run_hash = j.at("run_hash").get<std::string>();
  r.index = j.at("index").get<std::size_t>();
  r.instance = j.at("instance").get<std::string>();
  r.instance_name = j.at("instance_name").get<std::string>();
  r.label = j.at("label").get<std::string>();
  r.planner = j.at("planner").get<std::string>();
  r.seed = j.at("seed").get<std::uint64_t>();
  r.outcome = j.at("outcome").get<std::string>();
  r.exit_code = j.at("exit_code").get<int>();
  r.signal = j.at("signal").get<int>();
  r.wall_s = j.at("wall_s").get<double>();
  r.max_rss_mb = j.at("max_rss_mb").get<double>();
  r.solved = j.at("solved").get<bool>();
  r.status = j.at("status").get<std::string>();
  r.status_code = j.at("status_code").get<int>();
  r.message = j.at("message").get<std::string>();
  read_opt(j, "time_s", r.time_s);
  read_opt(j, "cpu_s", r.cpu_s);
  read_times_and_counts(j, r);
  read_opt(j, "path_length", r.path_length);
  read_opt(j, "path_length_translation", r.path_length_translation);
  read_opt(j, "max_penetration", r.max_penetration);
  read_opt(j, "exact_max_penetration", r.exact_max_penetration);
  read_opt(j, "revalidation_valid", r.revalidation_valid);
  read_opt(j, "replay_verdict", r.replay_verdict);
  r.started_at = j.value("started_at", std::string());
  r.finished_at = j.value("finished_at", std::string());
  r.host = j.value("host", std::string());
  return r;
}

RunResult make_result(const Run& run, const ProcessOutcome& p, const fs::path& run_dir,
                      const std::string& started_at) {
  RunResult r;
  r.run_id = run.id;
  r.run_hash = run.hash;
  r.index = run.index;
  r.instance = run.instance;
  r.instance_name = run.instance_name;
  r.label = run.label;
  r.planner = run.planner;
  r.seed = run.seed;
  r.exit_code = p.exit_code;
  r.signal = p.signal;
  r.wall_s = p.wall_s;
  r.max_rss_mb = p.max_rss_mb;
  r.cpu_s = p.cpu_s;
  r.started_at = started_at;
  r.finished_at = now_iso();
  r.host = host_name();
  const auto report = plan_report(run_dir);
  if (report) fill_from_report(r, *report);
  const std::string err = tail(run_dir / "stderr.txt", 8192);
  // The plan's report says so (its search stopped at the cap, or the handler wrote it), or
  // stderr does.
  const json memory = report ? report->value("memory", json::object()) : json::object();
  const bool out_of_memory = memory.value("limit_reached", false) ||
                             memory.value("out_of_memory", false) ||
                             err.find("bad_alloc") != std::string::npos ||
                             err.find("Cannot allocate memory") != std::string::npos ||
                             err.find("out of memory") != std::string::npos ||
                             err.find("failed to map segment") != std::string::npos;
  auto crash = [&](const std::string& outcome, const std::string& why) {
    r.outcome = outcome;
    r.solved = false;
    r.status = outcome == "memory" ? "memory exceeded" : "crash";
    r.status_code = 7;  // OMPL's CRASH
    r.message = why;
  };
  if (p.timed_out) {
    r.outcome = "timeout";
    r.solved = false;
    r.status = "timeout (killed by the watchdog)";
    r.status_code = 4;  // OMPL's TIMEOUT
    r.message =
        "no result within the time limit + grace; stopped after " + std::to_string(p.wall_s) + " s";
  } else if (p.signal != 0) {
    crash(out_of_memory ? "memory" : "crashed", "killed by signal " + std::to_string(p.signal) +
                                                    " (" + strsignal(p.signal) + ")" +
                                                    (err.empty() ? "" : ": " + last_line(err)));
  } else if (p.exit_code == 0) {
    r.outcome = "ok";
  } else if (p.exit_code == 2) {
    r.outcome = "input-error";
    r.solved = false;
    r.message = last_line(err);
  } else if (p.exit_code == 130) {
    r.outcome = "interrupted";
    r.solved = false;
  } else if (p.exit_code == 1 && report && !out_of_memory) {
    r.outcome = "failed";
  } else if (out_of_memory && report && report->contains("message")) {
    crash("memory", "exit code " + std::to_string(p.exit_code) + ": " +
                        report->value("message", std::string()));
  } else {
    crash(out_of_memory ? "memory" : "crashed", "exit code " + std::to_string(p.exit_code) +
                                                    (report ? "" : " without a report") +
                                                    (err.empty() ? "" : ": " + last_line(err)));
  }
  return r;
}

std::optional<RunResult> read_result(const fs::path& run_dir) {
  const fs::path f = run_dir / "result.json";
  if (!fs::is_regular_file(f)) return std::nullopt;
  try {
    return result_from_json(json::parse(read_file(f)));
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0 || !buf[0]) return "unknown";
  std::string h(buf);
  for (char& c : h)
    if (std::isspace(static_cast<unsigned char>(c))) c = '_';
  return h;
}

fs::path spec_file(const fs::path& sweep_dir) {
  return sweep_dir / "spec.json";
}

std::string now_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03dZ", buf, static_cast<int>(ms));
  return out;
}

SweepData load_sweeps(const std::vector<fs::path>& dirs) {
  if (dirs.empty()) throw InputError("no sweep folder given");
  SweepData d;
  std::map<std::string, RunResult> by_id;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const fs::path f = spec_file(dirs[i]);
    if (!fs::is_regular_file(f))
      throw InputError(dirs[i].string() + " is not a sweep folder (no spec.json)");
    const BenchSpec spec = load_spec(f);
    const std::string hash = spec_hash(spec);
    if (i == 0) {
      d.spec = spec;
      d.spec_hash = hash;
    } else if (hash != d.spec_hash) {
      throw InputError(dirs[i].string() + " holds a different sweep (spec hash " + hash +
                       ") than " + dirs[0].string() + " (" + d.spec_hash +
                       "); only shards of one spec can be merged");
    }
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dirs[i] / "runs", ec)) {
      if (!e.is_directory()) continue;
      if (auto r = read_result(e.path()))
        by_id.emplace(r->run_id, std::move(*r));
      else if (fs::exists(e.path() / "result.json"))  // torn or edited: say so, not only "missing"
        std::cerr << "warning: " << (e.path() / "result.json").string()
                  << " is unreadable; the run counts as missing (`cmg bench run` redoes it)\n";
    }
  }
  const auto runs = make_run_list(d.spec);
  d.expected = runs.size();
  for (const auto& run : runs) {
    auto it = by_id.find(run.id);
    if (it == by_id.end() || it->second.run_hash != run.hash || it->second.outcome == "interrupted")
      continue;
    d.collect_seconds += it->second.wall_s;
    d.results.push_back(std::move(it->second));
  }
  return d;
}

}  // namespace cmg::bench
