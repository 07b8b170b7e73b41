// Benchmark harness, pure parts: the run list, shards, spec parsing and the OMPL log layout.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "bench/harness/report.h"
#include "bench/harness/run_list.h"
#include "bench/harness/spec.h"
#include "models/error.h"
#include "tests/test_helpers.h"

namespace cmg::bench {
namespace {

using nlohmann::json;

BenchSpec three_by_three() {
  BenchSpec s;
  s.instances = {"/data/b/instance.json", "/data/a.json", "/data/c/instance.json"};
  s.planners = {{"cmg", "cmg", json::object()},
                {"rrt-fine", "rrt", json{{"eta", 0.005}}},
                {"RRTConnect", "RRTConnect", json::object()}};
  s.seeds = {4, 1, 9};
  return s;
}

TEST(BenchRunList, IsDeterministicAndOrderedInstancePlannerSeed) {
  const auto a = make_run_list(three_by_three());
  const auto b = make_run_list(three_by_three());
  ASSERT_EQ(a.size(), 27u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_EQ(a[i].index, i);
    ids.insert(a[i].id);
  }
  EXPECT_EQ(ids.size(), a.size());
  // Instances as given, then planners in spec order, then seeds in spec order.
  EXPECT_EQ(a[0].instance_name, "b");
  EXPECT_EQ(a[9].instance_name, "a");
  EXPECT_EQ(a[3].label, "rrt-fine");
  EXPECT_EQ(a[1].seed, 1u);
  EXPECT_EQ(a[3].params["eta"], 0.005);
  EXPECT_EQ(a[0].id.substr(0, 9), "b.cmg.s4.") << a[0].id;
}

TEST(BenchRunList, IdChangesOnlyForTheRunsWhoseParametersChange) {
  BenchSpec s = three_by_three();
  const auto before = make_run_list(s);
  s.planners[1].params["eta"] = 0.01;
  const auto after = make_run_list(s);
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (after[i].label == "rrt-fine")
      EXPECT_NE(before[i].id, after[i].id);
    else
      EXPECT_EQ(before[i].id, after[i].id);
  }
  s.jobs = 7;  // concurrency does not change results
  EXPECT_EQ(make_run_list(s)[0].id, after[0].id);
  s.time_limit_s = 1;
  EXPECT_NE(make_run_list(s)[0].id, after[0].id);
}

TEST(BenchRunList, APlannerWithItsOwnSeedsRunsThoseAndKeepsItsIds) {
  BenchSpec s = three_by_three();
  const auto before = make_run_list(s);
  s.planners[2].seeds = {9, 2};  // RRTConnect: seed 9 as before, seed 2 new, 4 and 1 dropped
  const auto after = make_run_list(s);
  ASSERT_EQ(after.size(), 3u * (3 + 3 + 2));
  std::set<std::string> ids_before;
  for (const auto& r : before) ids_before.insert(r.id);
  int rrtconnect = 0;
  for (const auto& r : after) {
    if (r.label != "RRTConnect") {
      EXPECT_EQ(ids_before.count(r.id), 1u) << r.id;  // the others are the same runs
      continue;
    }
    ++rrtconnect;
    EXPECT_TRUE(r.seed == 9 || r.seed == 2) << r.seed;
    EXPECT_EQ(ids_before.count(r.id), r.seed == 9 ? 1u : 0u) << r.id;
  }
  EXPECT_EQ(rrtconnect, 6);
  EXPECT_EQ(s.most_seeds(), 3u);
  // The resolved spec carries the planner's seeds only where given (other sweeps' hashes stay).
  const json j = to_json(s);
  EXPECT_EQ(j["planners"][2]["seeds"], json({9, 2}));
  EXPECT_FALSE(j["planners"][0].contains("seeds"));
}

TEST(BenchRunList, ShardsPartitionTheRunList) {
  const auto all = make_run_list(three_by_three());
  for (int n = 1; n <= 6; ++n) {
    std::multiset<std::string> seen;
    std::size_t smallest = all.size(), largest = 0;
    for (int i = 1; i <= n; ++i) {
      const auto part = select_shard(all, parse_shard(std::to_string(i) + "/" + std::to_string(n)));
      for (const auto& r : part) {
        seen.insert(r.id);
        EXPECT_EQ(r.index % n, static_cast<std::size_t>(i - 1));
      }
      smallest = std::min(smallest, part.size());
      largest = std::max(largest, part.size());
    }
    EXPECT_EQ(seen.size(), all.size()) << n;
    for (const auto& r : all) EXPECT_EQ(seen.count(r.id), 1u) << r.id;
    EXPECT_LE(largest - smallest, 1u);
  }
}

TEST(BenchRunList, BadShardSyntaxIsRejected) {
  EXPECT_EQ(parse_shard("2/3").index, 2);
  EXPECT_EQ(parse_shard("2/3").count, 3);
  for (const char* bad : {"3/2", "0/2", "1/0", "a/b", "1", "1/2/3", "/2", "2/", "-1/2", " 1/2", ""})
    EXPECT_THROW(parse_shard(bad), InputError) << bad;
}

TEST(BenchSpecFile, StrictKeysNameTheKeyAndListTheAllowedOnes) {
  const json ok = {{"instances", {"x.json"}}, {"planners", {"cmg", {{"planner", "rrt"}}}}};
  const BenchSpec s = spec_from_json(ok, "/base");
  EXPECT_EQ(s.instances[0], "/base/x.json");
  EXPECT_EQ(s.planners[1].label, "rrt");
  json bad = ok;
  bad["time_limit"] = 3;
  try {
    spec_from_json(bad, "/");
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown key(s) time_limit"), std::string::npos) << m;
    EXPECT_NE(m.find("time_limit_s"), std::string::npos) << m;
  }
  json bad_planner = ok;
  bad_planner["planners"][1]["lable"] = "x";
  EXPECT_THROW(spec_from_json(bad_planner, "/"), InputError);
  json reserved = ok;
  reserved["params"] = {{"seed", 3}};
  EXPECT_THROW(spec_from_json(reserved, "/"), InputError);
  json dup = ok;
  dup["planners"] = {"cmg", "cmg"};
  EXPECT_THROW(spec_from_json(dup, "/"), InputError);
  json seeds = ok;
  seeds["seeds"] = 3;
  EXPECT_EQ(spec_from_json(seeds, "/").seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  seeds["seeds"] = {7, 2};
  EXPECT_EQ(spec_from_json(seeds, "/").seeds, (std::vector<std::uint64_t>{7, 2}));
  for (const json& wrong : {json(0), json::array({1, -1}), json::array({1.5}), json::array()}) {
    seeds["seeds"] = wrong;  // -1 must not become 2^64 - 1, nor 1.5 become 1
    EXPECT_THROW(spec_from_json(seeds, "/"), InputError) << wrong.dump();
    json own = ok;  // a planner's own seeds follow the same rule
    own["planners"][1]["seeds"] = wrong;
    EXPECT_THROW(spec_from_json(own, "/"), InputError) << wrong.dump();
  }
  json own = ok;
  own["planners"][1]["seeds"] = 2;
  EXPECT_EQ(spec_from_json(own, "/").planners[1].seeds, (std::vector<std::uint64_t>{1, 2}));
  EXPECT_TRUE(spec_from_json(own, "/").planners[0].seeds.empty());
  BenchSpec unknown = s;
  EXPECT_THROW(validate(unknown, {"cmg"}), InputError);  // "rrt" is not in the list
  EXPECT_NO_THROW(validate(unknown, {"cmg", "rrt"}));
}

TEST(BenchSpecFile, FoldersExpandSortedAndMissingPathsAreErrors) {
  const auto dir = test::scratch_dir("bench_resolve");
  for (const char* d : {"zeta", "alpha"}) {
    std::filesystem::create_directories(dir / d);
    std::ofstream(dir / d / "instance.json") << "{}";
  }
  std::ofstream(dir / "mid.json") << "{}";
  std::ofstream(dir / "notes.txt") << "x";
  BenchSpec s;
  s.instances = {dir.string()};
  s.planners = {{"cmg", "cmg", json::object()}};
  const BenchSpec r = resolve(s);
  ASSERT_EQ(r.instances.size(), 3u);
  EXPECT_EQ(instance_name(r.instances[0]), "alpha");
  EXPECT_EQ(instance_name(r.instances[1]), "mid");
  EXPECT_EQ(instance_name(r.instances[2]), "zeta");
  s.instances = {(dir / "nope.json").string()};
  EXPECT_THROW(resolve(s), InputError);
}

TEST(BenchOmplLog, PropertiesSortedValuesEndWithSemicolonSpace) {
  SweepData d;
  d.spec = three_by_three();
  d.spec.instances = {"/data/p/instance.json"};
  d.spec_hash = spec_hash(d.spec);
  RunResult r;
  r.instance_name = "p";
  r.label = "cmg";
  r.seed = 4;
  r.outcome = "ok";
  r.solved = true;
  r.status_code = 6;
  r.time_s = 1.5;
  r.nodes = 42;
  d.results = {r};
  const std::string log = ompl_log(d, "p");
  EXPECT_NE(log.find("Experiment p\n"), std::string::npos);
  EXPECT_NE(log.find("3 planners\n"), std::string::npos);
  const auto props = log.find(" properties for each run\n");
  ASSERT_NE(props, std::string::npos);
  std::istringstream in(log.substr(log.rfind('\n', props) + 1));
  int n = 0;
  in >> n;
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) {
    std::getline(in, line);
    names.push_back(line);
  }
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_NE(std::find(names.begin(), names.end(), "time REAL"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "solved BOOLEAN"), names.end());
  std::getline(in, line);
  EXPECT_EQ(line, "1 runs");
  std::getline(in, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ';'), n);
  EXPECT_TRUE(line.ends_with("; ")) << line;
}

// Booleans reach `cmg plan` as "--key=value", which suits flags and options that take a value;
// false used to give nothing, so an option whose default is true could not be turned off.
TEST(BenchSpecFile, PlanArgumentsPassBooleansWithTheirValue) {
  const json params = {{"eta", 0.01},
                       {"retraction", "adam"},
                       {"no-tangent-cone", true},
                       {"reverse-contacts", false}};
  EXPECT_EQ(plan_arguments(params),
            (std::vector<std::string>{"--eta", "0.01", "--no-tangent-cone=true", "--retraction",
                                      "adam", "--reverse-contacts=false"}));
}

TEST(BenchSpecFile, PresetsAreTheDocumentedSweeps) {
  const BenchSpec q = preset("quick", "/data/rotational");
  EXPECT_EQ(q.instances, std::vector<std::string>{"/data/rotational"});
  ASSERT_EQ(q.planners.size(), 8u);
  EXPECT_EQ(q.planners[0].planner, "cmg");
  // The sampler's ablation: cmg with uniform samples, next to it.
  EXPECT_EQ(q.planners[1].label, "cmg-uniform");
  EXPECT_EQ(q.planners[1].planner, "cmg");
  EXPECT_EQ(q.planners[1].params, json({{"sampler", "uniform"}}));
  EXPECT_EQ(q.planners[2].planner, "trrrt");
  EXPECT_EQ(q.planners[7].planner, "BITstar");
  EXPECT_EQ(q.seeds.size(), 2u);
  EXPECT_EQ(q.jobs, 2);
  // 10 instances: 160 runs of at most limit + ~1.5 s (measured, docs/bench.md), 2 at a time,
  // must stay under 30 minutes.
  EXPECT_LE(10 * 8 * q.seeds.size() * (q.time_limit_s + 1.5) / q.jobs, 30 * 60);
  EXPECT_EQ(q.params, json({{"no-cache", true}}));
  const BenchSpec p = preset("paper", "/data/rotational");
  EXPECT_EQ(p.seeds.size(), 10u);
  EXPECT_EQ(p.time_limit_s, 4 * 3600);
  EXPECT_THROW(preset("slow", "/"), InputError);
  // The resolved spec round-trips through its JSON form (spec.json of a sweep folder).
  EXPECT_EQ(spec_hash(spec_from_json(to_json(q), "/")), spec_hash(q));
}

}  // namespace
}  // namespace cmg::bench
