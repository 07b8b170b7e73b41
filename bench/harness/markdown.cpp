// Markdown report: the paper's Table 1 (per planner: success rate and time of the successful runs
// in minutes) and one table per instance.
#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>

#include "bench/harness/report.h"

namespace cmg::bench {
namespace {

std::optional<double> median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::optional<double> mean(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::string fmt(const std::optional<double>& v, const char* f = "%.3g") {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, *v);
  return buf;
}

struct Group {
  std::size_t runs = 0, solved = 0;
  std::size_t replay_failed = 0;  ///< solved runs whose replay did not pass
  std::vector<double> times, lengths, penetrations, exact_penetrations;
  std::vector<double> cpu_shares;  ///< every run's cpu_s / (wall_s x threads)
  std::map<std::string, std::size_t> outcomes;
  void add(const RunResult& r, int threads) {
    ++runs;
    ++outcomes[r.outcome];
    if (r.cpu_s && r.wall_s > 0) cpu_shares.push_back(*r.cpu_s / (r.wall_s * threads));
    if (!r.solved) return;
    ++solved;
    if (r.replay_verdict && *r.replay_verdict != "pass") ++replay_failed;
    // The paper's running time: SDF grids (build, or load on a cache hit) + refine + search.
    if (r.time_s) times.push_back(*r.time_s + r.sdf_s.value_or(0.0));
    if (r.path_length) lengths.push_back(*r.path_length);
    if (r.max_penetration) penetrations.push_back(*r.max_penetration);
    if (r.exact_max_penetration) exact_penetrations.push_back(*r.exact_max_penetration);
  }
  std::string outcome_text() const {
    std::string s;
    for (const auto& [k, n] : outcomes)
      if (k != "ok" && k != "failed") s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + k;
    if (replay_failed)
      s += (s.empty() ? "" : ", ") + std::to_string(replay_failed) + " replay failed";
    return s.empty() ? "-" : s;
  }
};

}  // namespace

std::string markdown_report(const SweepData& d) {
  const BenchSpec& s = d.spec;
  std::ostringstream o;
  o << "# Benchmark `" << s.name << "`\n\n";
  o << d.results.size() << " of " << d.expected << " runs finished";
  if (d.results.size() < d.expected) o << " (**" << d.expected - d.results.size() << " missing**)";
  bool same_seeds = true;
  for (const auto& p : s.planners) same_seeds = same_seeds && s.seeds_of(p) == s.seeds;
  if (same_seeds) {
    o << "; " << s.seeds.size() << " seed(s) per instance and planner";
  } else {
    o << "; seeds per instance:";
    for (const auto& p : s.planners) o << " " << p.label << " " << s.seeds_of(p).size();
  }
  o << ", time limit " << s.time_limit_s << " s";
  if (!s.problem_time_limits.empty()) {
    o << " (OMPL.app problems: their [benchmark] time_limit,";
    for (const auto& [instance, limit] : s.problem_time_limits)
      o << " " << instance_name(instance) << " " << limit << " s";
    o << ")";
  }
  o << " (+ " << s.grace_s << " s grace), memory cap " << s.memory_limit_mb << " MB, " << s.threads
    << " thread(s) per run; spec hash `" << d.spec_hash << "`.\n\n";

  std::map<std::string, Group> overall;
  Group all;
  for (const auto& r : d.results) {
    overall[r.label].add(r, s.threads);
    all.add(r, s.threads);
  }
  if (!all.cpu_shares.empty())
    o << "CPU share per run (CPU time / (wall time x threads); 1.00 = the run had its cores to "
         "itself, lower = the machine was oversubscribed and times are inflated): median "
      << fmt(median(all.cpu_shares), "%.2f") << ", lowest "
      << fmt(*std::min_element(all.cpu_shares.begin(), all.cpu_shares.end()), "%.2f") << ".\n\n";
  o << "## All instances (paper Table 1)\n\n";
  o << "Success: solved (reached the goal, densely re-validated and within delta by the exact "
       "check); a solved run whose replay failed is counted here too, and listed as `replay "
       "failed` in the last column. AST: average success time, the running time of the successful "
       "runs including the "
       "SDF grids (build, or load on a cache hit) + refine + search, as in the paper.\n\n";
  o << "| planner | runs | success (%) | AST (min) | median success time (min) | crashes, "
       "timeouts, ... |\n";
  o << "|---|---|---|---|---|---|\n";
  for (const auto& p : s.planners) {
    const Group& g = overall[p.label];
    const auto pct = g.runs ? std::optional<double>(100.0 * static_cast<double>(g.solved) /
                                                    static_cast<double>(g.runs))
                            : std::nullopt;
    auto minutes = [](std::optional<double> v) {
      return v ? std::optional<double>(*v / 60.0) : std::nullopt;
    };
    o << "| " << p.label << " | " << g.runs << " | " << fmt(pct, "%.0f") << " | "
      << fmt(minutes(mean(g.times)), "%.3f") << " | " << fmt(minutes(median(g.times)), "%.3f")
      << " | " << g.outcome_text() << " |\n";
  }

  o << "\n## Per instance\n\n";
  o << "Solved / runs, median success time (s, as AST) and median path length (chart metric, "
       "normalized) "
       "of the solved runs, deepest re-validated penetration (input units) over them, and the "
       "deepest exact point depth of their written paths (`exact_check` of the plan report; - "
       "when not reported).\n";
  for (const auto& inst : instance_names(d)) {
    std::map<std::string, Group> groups;
    for (const auto& r : d.results)
      if (r.instance_name == inst) groups[r.label].add(r, s.threads);
    o << "\n### " << inst << "\n\n";
    o << "| planner | solved | median time (s) | median path length | max penetration | max "
         "exact depth | CPU share | crashes, timeouts, ... |\n";
    o << "|---|---|---|---|---|---|---|---|\n";
    for (const auto& p : s.planners) {
      const Group& g = groups[p.label];
      auto deepest = [](const std::vector<double>& v) {
        return v.empty() ? std::optional<double>() : *std::max_element(v.begin(), v.end());
      };
      const std::optional<double> pen = deepest(g.penetrations),
                                  exact = deepest(g.exact_penetrations);
      o << "| " << p.label << " | " << g.solved << "/" << g.runs << " | "
        << fmt(median(g.times), "%.2f") << " | " << fmt(median(g.lengths), "%.3f") << " | "
        << fmt(pen, "%.2g") << " | " << fmt(exact, "%.2g") << " | "
        << fmt(median(g.cpu_shares), "%.2f") << " | " << g.outcome_text() << " |\n";
    }
  }
  return o.str();
}

}  // namespace cmg::bench
