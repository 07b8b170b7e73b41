// Benchmark harness end to end: `cmg bench run/report` on the built-in puzzles (short runs) and
// on stand-in executables that crash, hang or sleep.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "bench/harness/results.h"
#include "models/atomic_file.h"
#include "tests/sanitizer_skip.h"
#include "tests/test_helpers.h"

namespace cmg::bench {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

int run(const std::string& args, const fs::path& log = "/dev/null") {
  const std::string cmd = std::string(CMG_EXE) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string scene(const std::string& name) {
  return std::string(CMG_SOURCE_DIR) + "/scenes/" + name + ".json";
}

/// A tiny real sweep: small grids, few samples, a fixed iteration budget (deterministic).
json tiny_spec(const std::vector<std::string>& scenes, const std::vector<std::string>& planners,
               int seeds) {
  json inst = json::array();
  for (const auto& s : scenes) inst.push_back(scene(s));
  return {{"name", "tiny"},
          {"instances", inst},
          {"planners", planners},
          {"seeds", seeds},
          // Sanitized code runs 5-10x slower: its runs get the same iterations, more wall time
          // (under ASan+UBSan on a loaded machine, 90 s let ring_on_rod's runs time out).
          {"time_limit_s", kShadowMemorySanitizer ? 300 : 30},
          {"grace_s", kShadowMemorySanitizer ? 600 : 60},
          {"threads", 1},
          {"jobs", 2},
          {"params",
           {{"sdf-resolution", 64},
            {"no-cache", true},
            {"max-iterations", 150},
            {"samples", 2000},
            {"validation-resolution", 0.005}}}};
}

fs::path write_spec(const fs::path& dir, const json& spec) {
  static int count = 0;  // a new file each time: a test may write several specs
  const fs::path f = dir / ("spec-" + std::to_string(++count) + ".json");
  write_file_atomic(f, spec.dump(2));
  return f;
}

std::map<std::string, RunResult> by_id(const SweepData& d) {
  std::map<std::string, RunResult> m;
  for (const auto& r : d.results) m[r.run_id] = r;
  return m;
}

void expect_same_results(const SweepData& a, const SweepData& b) {
  const auto ma = by_id(a), mb = by_id(b);
  ASSERT_EQ(ma.size(), mb.size());
  for (const auto& [id, r] : ma) {
    ASSERT_TRUE(mb.count(id)) << id;
    const RunResult& s = mb.at(id);
    EXPECT_EQ(r.outcome, s.outcome) << id;
    EXPECT_EQ(r.solved, s.solved) << id;
    EXPECT_EQ(r.iterations, s.iterations) << id;
    EXPECT_EQ(r.nodes, s.nodes) << id;
    EXPECT_EQ(r.path_length, s.path_length) << id;
  }
}

TEST(BenchSweep, ShardsMergedEqualTheUnshardedSweep) {
  const auto dir = test::scratch_dir("bench_shards");
  const auto spec = write_spec(dir, tiny_spec({"peg_in_hole", "ring_on_rod"}, {"cmg", "rrt"}, 2));
  ASSERT_EQ(run("bench run " + spec.string() + " --out " + (dir / "all").string(), dir / "all.log"),
            0)
      << read_file(dir / "all.log");
  ASSERT_EQ(run("bench run " + spec.string() + " --shard 1/2 --out " + (dir / "s1").string()), 0);
  ASSERT_EQ(run("bench run " + spec.string() + " --shard 2/2 --out " + (dir / "s2").string()), 0);
  const SweepData s1 = load_sweeps({dir / "s1"});
  EXPECT_EQ(s1.results.size(), 4u);
  for (const auto& r : s1.results) EXPECT_EQ(r.index % 2, 0u);
  ASSERT_EQ(run("bench report " + (dir / "s1").string() + " " + (dir / "s2").string() + " --out " +
                (dir / "merged").string()),
            0);
  const SweepData all = load_sweeps({dir / "all"});
  const SweepData merged = load_sweeps({dir / "merged"});
  ASSERT_EQ(all.results.size(), 8u);
  std::size_t solved = 0;
  for (const auto& r : all.results) {
    EXPECT_TRUE(r.outcome == "ok" || r.outcome == "failed") << r.run_id << " " << r.outcome;
    EXPECT_TRUE(r.iterations.has_value());
    solved += r.solved;
  }
  EXPECT_GT(solved, 0u);
  expect_same_results(all, merged);
  expect_same_results(all, load_sweeps({dir / "s1", dir / "s2"}));
  const std::string md = read_file(dir / "merged" / "report.md");
  EXPECT_NE(md.find("8 of 8 runs finished"), std::string::npos) << md;
  EXPECT_NE(md.find("| cmg | 4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("### ring_on_rod"), std::string::npos) << md;
}

/// A stand-in for `cmg plan`: seed 1 crashes (SIGSEGV), seed 2 hangs, seed 3 exits 2 (input
/// error), any other seed sleeps `nap` seconds and writes a solved report.
fs::path fake_planner(const fs::path& dir, double nap = 0.0) {
  const fs::path f = dir / "fake_plan.sh";
  write_file_atomic(f, R"(#!/bin/sh
seed=""; out=""
while [ $# -gt 0 ]; do
  case "$1" in --seed) seed=$2; shift;; --out) out=$2; shift;; esac
  shift
done
case "$seed" in
  1) kill -SEGV $$ ;;
  2) sleep 60 ;;
  3) echo "error: bad input" >&2; exit 2 ;;
  10) printf '{"solved": true, "status": "exact solution", "status_code": 6, "message": "fake", "planning_time_s": 0.25, "verification": {"verdict": "fail"}}' > "$out/fake.path.json"; exit 1 ;;
esac
sleep )" + std::to_string(nap) +
                           R"(
printf '{"solved": true, "status": "exact solution", "status_code": 6, "message": "fake", "planning_time_s": 0.25, "counts": {"iterations": %s}}' "$seed" > "$out/fake.path.json"
exit 0
)");
  fs::permissions(f, fs::perms::owner_all);
  return f;
}

json fake_spec(const std::vector<int>& seeds, double limit = 1.0) {
  return {{"name", "fake"},
          {"instances", {scene("peg_in_hole")}},
          {"planners", {"cmg"}},
          {"seeds", seeds},
          {"time_limit_s", limit},
          {"grace_s", 0.5},
          {"jobs", 2}};
}

TEST(BenchSweep, CrashHangAndInputErrorAreRecordedAndTheSweepGoesOn) {
  const auto dir = test::scratch_dir("bench_crash");
  const auto exe = fake_planner(dir);
  const auto spec = write_spec(dir, fake_spec({1, 2, 3, 4, 5, 10}));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run("bench run " + spec.string() + " --kill-after 1 --executable " + exe.string() +
                    " --out " + (dir / "out").string(),
                dir / "log"),
            0)
      << read_file(dir / "log");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 20.0);  // the hang was cut at time limit + grace, not after 60 s
  const SweepData d = load_sweeps({dir / "out"});
  ASSERT_EQ(d.results.size(), 6u);
  std::map<std::uint64_t, RunResult> by_seed;
  for (const auto& r : d.results) by_seed[r.seed] = r;
  EXPECT_EQ(by_seed[1].outcome, "crashed");
  EXPECT_EQ(by_seed[1].signal, SIGSEGV);
  EXPECT_EQ(by_seed[1].status_code, 7);
  EXPECT_EQ(by_seed[2].outcome, "timeout");
  EXPECT_GE(by_seed[2].wall_s, 1.5);
  EXPECT_EQ(by_seed[2].status_code, 4);
  // CPU time is the process tree's, not wall time: the hung (sleeping) run used almost none.
  ASSERT_TRUE(by_seed[2].cpu_s.has_value());
  EXPECT_GE(*by_seed[2].cpu_s, 0.0);
  EXPECT_LT(*by_seed[2].cpu_s, 0.2 * by_seed[2].wall_s);
  EXPECT_EQ(by_seed[3].outcome, "input-error");
  EXPECT_EQ(by_seed[3].message, "error: bad input");
  for (std::uint64_t s : {4, 5}) {
    EXPECT_EQ(by_seed[s].outcome, "ok");
    EXPECT_TRUE(by_seed[s].solved);
    EXPECT_EQ(by_seed[s].iterations, s);
  }
  // Solved by the planner, failed by its replay (exit 1): a success that the report flags.
  EXPECT_EQ(by_seed[10].outcome, "failed");
  EXPECT_TRUE(by_seed[10].solved);
  EXPECT_EQ(by_seed[10].replay_verdict, "fail");
  const std::string md = read_file(dir / "out" / "report.md");
  EXPECT_NE(md.find("| cmg | 6 | 50 | 0.004 | 0.004 |"), std::string::npos) << md;  // 0.25 s
  EXPECT_NE(md.find("1 crashed"), std::string::npos) << md;
  EXPECT_NE(md.find("1 timeout"), std::string::npos) << md;
  EXPECT_NE(md.find("1 replay failed"), std::string::npos) << md;
  const std::string csv = read_file(dir / "out" / "runs.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);
}

std::string started_at(const fs::path& run_dir) {
  return json::parse(read_file(run_dir / "run.json"))["started_at"].get<std::string>();
}

TEST(BenchSweep, InterruptKeepsFinishedRunsAndResumeRedoesOnlyTheRest) {
  const auto dir = test::scratch_dir("bench_resume");
  const auto exe = fake_planner(dir, 0.4);
  const auto spec = write_spec(dir, fake_spec({4, 5, 6, 7, 8, 9}, 30));
  const std::string cmd = "bench run " + spec.string() + " --jobs 1 --executable " + exe.string() +
                          " --out " + (dir / "out").string();
  // Interrupt (SIGINT, as Ctrl-C) after the first run.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open((dir / "log1").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(CMG_EXE, CMG_EXE, "bench", "run", spec.c_str(), "--jobs", "1", "--executable",
            exe.c_str(), "--out", (dir / "out").c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait for the first finished run (not a fixed time: the machine may be loaded).
  auto finished = [&] {
    std::size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "out" / "runs", ec))
      n += fs::exists(e.path() / "result.json");
    return n;
  };
  for (int i = 0; i < 600 && finished() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << read_file(dir / "log1");
  const SweepData partial = load_sweeps({dir / "out"});
  ASSERT_GE(partial.results.size(), 1u);
  ASSERT_LT(partial.results.size(), 6u);
  EXPECT_TRUE(fs::exists(dir / "out" / "report.md"));  // reports of what finished
  const std::size_t done = partial.results.size();
  std::map<std::string, std::string> stamps;
  for (const auto& r : partial.results)
    stamps[r.run_id] = started_at(dir / "out" / "runs" / r.run_id);

  // Resume: only the unfinished runs run.
  ASSERT_EQ(run(cmd, dir / "log2"), 0) << read_file(dir / "log2");
  EXPECT_NE(read_file(dir / "log2").find(std::to_string(done) + " already finished"),
            std::string::npos)
      << read_file(dir / "log2");
  const SweepData full = load_sweeps({dir / "out"});
  ASSERT_EQ(full.results.size(), 6u);
  for (const auto& [id, stamp] : stamps)
    EXPECT_EQ(started_at(dir / "out" / "runs" / id), stamp) << id;

  // Delete one result: a rerun executes exactly that run.
  const std::string victim = full.results[2].run_id;
  std::map<std::string, std::string> before;
  for (const auto& r : full.results) before[r.run_id] = started_at(dir / "out" / "runs" / r.run_id);
  fs::remove(dir / "out" / "runs" / victim / "result.json");
  ASSERT_EQ(run(cmd, dir / "log3"), 0);
  EXPECT_NE(read_file(dir / "log3").find("5 already finished, 1 to run"), std::string::npos)
      << read_file(dir / "log3");
  for (const auto& [id, stamp] : before) {
    if (id == victim)
      EXPECT_NE(started_at(dir / "out" / "runs" / id), stamp);
    else
      EXPECT_EQ(started_at(dir / "out" / "runs" / id), stamp) << id;
  }
  EXPECT_EQ(load_sweeps({dir / "out"}).results.size(), 6u);
}

TEST(BenchSweep, BadInputIsRejectedWithANonZeroExit) {
  const auto dir = test::scratch_dir("bench_bad");
  const auto good = tiny_spec({"peg_in_hole"}, {"cmg"}, 1);
  const auto spec = write_spec(dir, good).string();
  auto expect_error = [&](const std::string& args, const std::string& message) {
    EXPECT_EQ(run(args, dir / "err"), 2) << args;
    const std::string err = read_file(dir / "err");
    EXPECT_NE(err.find(message), std::string::npos) << args << "\n" << err;
  };
  expect_error("bench run " + spec + " --shard 3/2 --dry-run", "I must be in [1, N]");
  expect_error("bench run " + spec + " --shard 0/2 --dry-run", "I must be in [1, N]");
  expect_error("bench run " + spec + " --shard x --dry-run", "expected I/N");
  expect_error("bench run " + spec + " --kill-after nan --dry-run", "--kill-after");  // no SIGKILL
  expect_error("bench run " + spec + " --kill-after -1 --dry-run", "--kill-after");
  expect_error("bench run --dry-run", "give either a spec file or --preset");
  json j = good;
  j["timelimit"] = 3;
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run",
               "unknown key(s) timelimit");
  j = good;
  j["planners"] = {"cmg", "NotAPlanner"};
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run",
               "unknown planner \"NotAPlanner\"");
  j = good;
  j["instances"] = {(dir / "missing.json").string()};
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "does not exist");
  j = good;
  j["params"]["etaa"] = 0.1;
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "--etaa");
  // Limits every run would fail or crash under (input error, segfault, libgomp out of memory).
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, double>>{{"time_limit_s", 1e300},
                                                   {"memory_limit_mb", 1},
                                                   {"memory_limit_mb", 1e300},
                                                   {"threads", 1e9}}) {
    j = good;
    j[key] = value;
    expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "\"" + key + "\"");
  }
  // Unchecked, 4294967297 wraps to 1 (one job at a time, silently), 2.5 is truncated to 2,
  // 100000000 seeds fill the run list for over a minute, and grace 1e20 never kills a run.
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, json>>{{"jobs", json(std::int64_t{4294967297})},
                                                 {"threads", json(std::int64_t{4294967297})},
                                                 {"jobs", json(2.5)},
                                                 {"seeds", json(100000000)},
                                                 {"grace_s", json(1e20)}}) {
    j = good;
    j[key] = value;
    expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "\"" + key + "\"");
  }
  // Known options are checked as `cmg plan` checks them: range, and the planner reads them.
  j = good;
  j["params"]["eta"] = -1;
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "--eta must be");
  j = tiny_spec({"peg_in_hole"}, {"trrrt"}, 1);
  j["params"]["refine-factor"] = 5;
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "does not read it");
  // A boolean reaches the planner with its value, false included (it was dropped before).
  j = tiny_spec({"peg_in_hole"}, {"trrrt"}, 1);
  j["params"]["reverse-contacts"] = false;
  j["params"]["lazy-edges"] = true;
  EXPECT_EQ(run("bench run " + write_spec(dir, j).string() + " --dry-run", dir / "bools"), 0);
  const std::string bools = read_file(dir / "bools");
  EXPECT_NE(bools.find("--reverse-contacts=false"), std::string::npos) << bools;
  EXPECT_NE(bools.find("--lazy-edges=true"), std::string::npos) << bools;
  j["params"]["equality-rescue"] = false;  // trrrt reads it; rrt does not
  j["planners"] = {"rrt"};
  j["params"].erase("reverse-contacts");
  expect_error("bench run " + write_spec(dir, j).string() + " --dry-run", "does not read it");
  // A folder holding another sweep is refused, and so is merging different sweeps.
  const auto a = dir / "a", b = dir / "b";
  const auto exe = fake_planner(dir);
  const auto fa = write_spec(dir, fake_spec({4}));
  ASSERT_EQ(
      run("bench run " + fa.string() + " --executable " + exe.string() + " --out " + a.string()),
      0);
  const auto fb = write_spec(dir, fake_spec({5}));
  expect_error(
      "bench run " + fb.string() + " --executable " + exe.string() + " --out " + a.string(),
      "holds another sweep");
  ASSERT_EQ(
      run("bench run " + fb.string() + " --executable " + exe.string() + " --out " + b.string()),
      0);
  expect_error("bench report " + a.string() + " " + b.string(), "holds a different sweep");
  expect_error("bench run " + spec + " --planners rrt --dry-run", "no planner labelled \"rrt\"");
  // --planners keeps only that planner's runs, with the ids of the full sweep.
  const auto two = write_spec(dir, tiny_spec({"peg_in_hole"}, {"cmg", "rrt"}, 2)).string();
  EXPECT_EQ(run("bench run " + two + " --dry-run", dir / "all"), 0);
  EXPECT_EQ(run("bench run " + two + " --planners rrt --dry-run", dir / "rrt"), 0);
  const std::string all = read_file(dir / "all"), only = read_file(dir / "rrt");
  EXPECT_NE(only.find("2 of 4 runs"), std::string::npos) << only;
  EXPECT_EQ(only.find("--planner cmg"), std::string::npos) << only;
  for (std::size_t at = only.find("peg_in_hole.rrt."); at != std::string::npos;
       at = only.find("peg_in_hole.rrt.", at + 1))
    EXPECT_NE(all.find(only.substr(at, only.find(' ', at) - at)), std::string::npos);
  // A dry run lists the runs with their commands and runs nothing.
  EXPECT_EQ(run("bench run " + spec + " --shard 1/1 --dry-run", dir / "dry"), 0);
  EXPECT_NE(
      read_file(dir / "dry").find(" plan " + scene("peg_in_hole") + " --planner cmg --seed 1"),
      std::string::npos)
      << read_file(dir / "dry");
}

bool have(const char* program) {
  return std::system((std::string("command -v ") + program + " > /dev/null 2>&1").c_str()) == 0;
}

TEST(BenchSweep, OmplLogParsesWithOmplBenchmarkStatistics) {
  if (!fs::exists("/usr/bin/ompl_benchmark_statistics") || !have("python3"))
    GTEST_SKIP() << "ompl_benchmark_statistics (Debian ompl-demos) not installed";
  const auto dir = test::scratch_dir("bench_ompl");
  const auto spec = write_spec(dir, tiny_spec({"peg_in_hole", "ring_on_rod"}, {"cmg", "rrt"}, 1));
  ASSERT_EQ(run("bench run " + spec.string() + " --out " + (dir / "out").string()), 0);
  const SweepData d = load_sweeps({dir / "out"});
  ASSERT_EQ(d.results.size(), 4u);
  const std::string db = (dir / "bench.db").string();
  const std::string cmd = "cd " + dir.string() + " && /usr/bin/ompl_benchmark_statistics -d " + db +
                          " out/ompl/peg_in_hole.log out/ompl/ring_on_rod.log > stats.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(dir / "stats.log");
  // Read the database back: one experiment per instance, one row per run, our columns present,
  // values equal to the result records.
  const std::string py = R"(import sqlite3, sys
c = sqlite3.connect(sys.argv[1])
print(c.execute('select count(*) from experiments').fetchone()[0])
for row in c.execute('select e.name, p.name, r.seed, r.solved, r.graph_states, r.oracle_calls, '
                     'r.max_penetration, r.status, r.outcome from runs r join experiments e on '
                     'r.experimentid = e.id join plannerConfigs p on r.plannerid = p.id '
                     'order by e.name, p.name, r.seed'):
    print(' '.join(str(x) for x in row))
print(c.execute('select count(*) from enums where name = "outcome"').fetchone()[0])
)";
  write_file_atomic(dir / "read.py", py);
  ASSERT_EQ(std::system(("python3 " + (dir / "read.py").string() + " " + db + " > " +
                         (dir / "rows.txt").string() + " 2>&1")
                            .c_str()),
            0)
      << read_file(dir / "rows.txt");
  std::istringstream rows(read_file(dir / "rows.txt"));
  int experiments = 0;
  rows >> experiments;
  EXPECT_EQ(experiments, 2);
  std::map<std::string, const RunResult*> expected;
  for (const auto& r : d.results) expected[r.instance_name + " " + r.label] = &r;
  for (int i = 0; i < 4; ++i) {
    std::string exp, planner, penetration, outcome;
    int seed = 0, solved = -1, status = -1;
    std::string states, calls;
    rows >> exp >> planner >> seed >> solved >> states >> calls >> penetration >> status >> outcome;
    ASSERT_TRUE(rows) << read_file(dir / "rows.txt");
    const RunResult* r = expected.at(exp + " " + planner);
    EXPECT_EQ(seed, 1);
    EXPECT_EQ(solved, r->solved ? 1 : 0);
    EXPECT_EQ(states, std::to_string(*r->nodes));
    EXPECT_EQ(calls, std::to_string(*r->oracle_queries));
    EXPECT_EQ(status, r->status_code);
    EXPECT_EQ(outcome, r->outcome == "ok" ? "0" : "1");
    EXPECT_EQ(penetration == "None", !r->max_penetration.has_value());
  }
  int outcome_enum = 0;
  rows >> outcome_enum;
  EXPECT_EQ(outcome_enum, 7);
}

TEST(BenchSweep, GnuParallelRunsTheShardsAndTheMergeEqualsOneSweep) {
  if (!have("parallel")) GTEST_SKIP() << "GNU parallel not installed";
  const auto dir = test::scratch_dir("bench_parallel");
  const auto spec = write_spec(dir, tiny_spec({"ring_on_rod"}, {"cmg", "rrt"}, 2)).string();
  ASSERT_EQ(run("bench run " + spec + " --jobs 2 --out " + (dir / "one").string()), 0);
  // The documented command: one process per shard, each in its own folder, then one merge;
  // `--sshlogin 2/:` is the --sshlogin mode with the local machine (":", 2 slots) as the host.
  const std::string cmd =
      "cd " + dir.string() +
      " && parallel --will-cite --halt now,fail=1 --sshlogin 2/: --workdir . " + CMG_EXE +
      " bench run " + spec +
      " --jobs 1 --no-progress --shard {}/2 --out shard-{} ::: 1 2 > par.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_file(dir / "par.log");
  ASSERT_EQ(run("bench report " + (dir / "shard-1").string() + " " + (dir / "shard-2").string() +
                " --out " + (dir / "merged").string()),
            0);
  const SweepData one = load_sweeps({dir / "one"}), merged = load_sweeps({dir / "merged"});
  EXPECT_EQ(one.results.size(), 4u);
  expect_same_results(one, merged);
  EXPECT_EQ(load_sweeps({dir / "shard-1"}).results.size(), 2u);
}

TEST(BenchSweep, SlurmArrayScriptRunsOneShardPerTask) {
  // No Slurm here: run the job script as two array tasks would, with Slurm's variables set.
  const auto dir = test::scratch_dir("bench_slurm");
  const auto exe = fake_planner(dir);
  const auto spec = write_spec(dir, fake_spec({4, 5, 6, 7, 8}));
  const std::string script = std::string(CMG_SOURCE_DIR) + "/bench/slurm/bench_array.sbatch";
  for (int task = 1; task <= 2; ++task) {
    // The stand-in planner goes through a tiny wrapper so the script's `cmg` is still CMG_EXE.
    const fs::path wrapper = dir / "cmg_wrapper.sh";
    write_file_atomic(wrapper, "#!/bin/sh\nexec " + std::string(CMG_EXE) + " \"$@\" --executable " +
                                   exe.string() + "\n");
    fs::permissions(wrapper, fs::perms::owner_all);
    const std::string cmd =
        "cd " + dir.string() + " && SLURM_ARRAY_TASK_COUNT=2 SLURM_ARRAY_TASK_MIN=1 " +
        "SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
        " SLURM_CPUS_PER_TASK=1 CMG=" + wrapper.string() + " bash " + script + " " + spec.string() +
        " " + (dir / "sweep").string() + " > task" + std::to_string(task) + ".log 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0)
        << read_file(dir / ("task" + std::to_string(task) + ".log"));
  }
  EXPECT_EQ(load_sweeps({dir / "sweep" / "shard-1"}).results.size(), 3u);
  EXPECT_EQ(load_sweeps({dir / "sweep" / "shard-2"}).results.size(), 2u);
  ASSERT_EQ(run("bench report " + (dir / "sweep" / "shard-1").string() + " " +
                (dir / "sweep" / "shard-2").string() + " --out " + (dir / "merged").string()),
            0);
  const SweepData merged = load_sweeps({dir / "merged"});
  ASSERT_EQ(merged.results.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(merged.results[i].index, i);
}

// A torn or edited result.json counts as a missing run (resume redoes it), and the report says
// which file it could not read instead of only "1 missing".
TEST(BenchSweep, AnUnreadableResultIsNamedAndCountsAsMissing) {
  const auto dir = test::scratch_dir("bench_corrupt");
  const auto spec = write_spec(dir, tiny_spec({"peg_in_hole"}, {"cmg"}, 1));
  ASSERT_EQ(run("bench run " + spec.string() + " --out " + (dir / "out").string()), 0);
  ASSERT_EQ(load_sweeps({dir / "out"}).results.size(), 1u);
  fs::path result;
  for (const auto& e : fs::directory_iterator(dir / "out" / "runs"))
    result = e.path() / "result.json";
  std::ofstream(result) << "{\"outcome\": 5";
  ASSERT_EQ(run("bench report " + (dir / "out").string() + " --out " + (dir / "rep").string(),
                dir / "err"),
            0);
  EXPECT_NE(read_file(dir / "err").find(result.string() + " is unreadable"), std::string::npos)
      << read_file(dir / "err");
  EXPECT_TRUE(load_sweeps({dir / "out"}).results.empty());
}

// The plan report (*.path.json) of a sweep's only run, if it wrote one.
std::optional<json> only_plan_report(const fs::path& sweep) {
  for (const auto& run : fs::directory_iterator(sweep / "runs"))
    for (const auto& e : fs::directory_iterator(run.path()))
      if (e.path().string().ends_with(".path.json")) return json::parse(read_file(e.path()));
  return std::nullopt;
}

TEST(BenchSweep, AnAllocationBeyondTheMemoryCapIsRecordedAsMemory) {
  CMG_SKIP_IN_SHADOW_SANITIZER_BUILD();
  // A 400^3 grid needs 256 MB on its own; the cap leaves room for the program's libraries only.
  const auto dir = test::scratch_dir("bench_memory");
  json spec = tiny_spec({"ring_on_rod"}, {"cmg"}, 1);
  spec["memory_limit_mb"] = 250;
  spec["params"]["sdf-resolution"] = 400;
  ASSERT_EQ(run("bench run " + write_spec(dir, spec).string() + " --out " + (dir / "out").string()),
            0);
  const SweepData d = load_sweeps({dir / "out"});
  ASSERT_EQ(d.results.size(), 1u);
  EXPECT_EQ(d.results[0].outcome, "memory") << d.results[0].message;
  EXPECT_FALSE(d.results[0].solved);
  // The plan's report is there too, naming the cause (written by the out-of-memory handler).
  const auto report = only_plan_report(dir / "out");
  ASSERT_TRUE(report.has_value());
  EXPECT_TRUE((*report)["memory"]["out_of_memory"].get<bool>());
  EXPECT_NE(d.results[0].message.find("out of memory"), std::string::npos) << d.results[0].message;
}

// At a cap just above what the program needs to start, the search stops before the cap with
// its report written ("memory limit reached") and the run is recorded as out of memory.
TEST(BenchSweep, AtTheMemoryCapTheSearchStopsAndTheReportSaysSo) {
  CMG_SKIP_IN_SHADOW_SANITIZER_BUILD();
  const auto dir = test::scratch_dir("bench_memory_cap");
  json spec = tiny_spec({"ring_on_rod"}, {"cmg"}, 1);
  ASSERT_EQ(
      run("bench run " + write_spec(dir, spec).string() + " --out " + (dir / "free").string()), 0);
  const SweepData free_run = load_sweeps({dir / "free"});
  ASSERT_EQ(free_run.results.size(), 1u);
  const auto free_report = only_plan_report(dir / "free");
  ASSERT_TRUE(free_report.has_value());
  // The address space the free run ended with, plus 32 MB: the program starts, but the search's
  // reserve (at least 64 MB) does not fit.
  const double space_mb =
      (*free_report)["memory"]["address_space_bytes"].get<double>() / (1024.0 * 1024.0);
  spec["memory_limit_mb"] = std::max(200.0, std::ceil(space_mb) + 32);
  ASSERT_EQ(run("bench run " + write_spec(dir, spec).string() + " --out " + (dir / "cap").string()),
            0);
  const SweepData d = load_sweeps({dir / "cap"});
  ASSERT_EQ(d.results.size(), 1u);
  EXPECT_EQ(d.results[0].outcome, "memory") << d.results[0].message;
  EXPECT_NE(d.results[0].message.find("memory limit reached"), std::string::npos)
      << d.results[0].message;
  const auto report = only_plan_report(dir / "cap");
  ASSERT_TRUE(report.has_value());
  EXPECT_TRUE((*report)["memory"]["limit_reached"].get<bool>());
  EXPECT_FALSE((*report)["solved"].get<bool>());
  EXPECT_EQ((*report)["memory"]["limit_bytes"].get<double>(),
            spec["memory_limit_mb"].get<double>() * 1024 * 1024);
}

}  // namespace
}  // namespace cmg::bench
