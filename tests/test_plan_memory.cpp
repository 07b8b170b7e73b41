// The planner's memory: the report's accounting of the tree and the boxes, and the search's stop
// before an address-space limit (the bench's memory cap).
#include <gtest/gtest.h>

#include "models/memory_usage.h"
#include "models/surface_sampler.h"
#include "planner/pipeline/planner_json.h"
#include "planner/search/rrt_planner.h"
#include "tests/sanitizer_skip.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// A small box to move around a static box (as the OMPL baselines' test).
struct BoxAroundBox {
  std::unique_ptr<ClearanceOracle> oracle;
  Config start, goal;
  BoxAroundBox() {
    const Mesh fixed = test::box_mesh({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
    const Mesh part = test::box_mesh({-0.06, -0.04, -0.04}, {0.06, 0.04, 0.04});
    SdfGridConfig c;
    c.resolution = 48;
    c.padding = 0.2;
    auto grid = std::make_shared<const SdfGrid>(SdfGrid::build(fixed, c));
    oracle = std::make_unique<ClearanceOracle>(grid, sample_surface(part, 1000, 3).points);
    start << -0.7, 0.0, 0.0, 0.0, 0.0, 0.0;
    goal << 1.4, 0.0, 0.0, 0.3, -0.2, 1.0;
  }
};

const BoxAroundBox& problem() {
  static const BoxAroundBox p;
  return p;
}

PlannerConfig config() {
  PlannerConfig c;
  c.seed = 3;
  c.threads = 1;
  c.time_limit = 30;
  c.max_iterations = 300;
  c.workspace = 2.0;
  return c;
}

TEST(PlanMemory, ReportCountsTheTreeAndTheBoxes) {
  const PlanResult r = plan_rrt(*problem().oracle, problem().start, problem().goal, config());
  const PlanStats& s = r.stats;
  ASSERT_GT(s.nodes, 1u);
  ASSERT_GT(s.boxes, 0u);
  EXPECT_FALSE(s.memory_limit_reached);
  EXPECT_GE(s.tree_bytes, s.nodes * sizeof(Config));  // at least the configurations
  EXPECT_GE(s.box_bytes, s.boxes * 6 * sizeof(float));
  EXPECT_LE(s.box_bytes, 2 * s.boxes * 6 * sizeof(float) + 4096);
  const auto j = memory_json(s);
  EXPECT_DOUBLE_EQ(j["bytes_per_million_nodes"].get<double>(), 1e6 * s.tree_bytes / s.nodes);
  EXPECT_DOUBLE_EQ(j["bytes_per_million_boxes"].get<double>(), 1e6 * s.box_bytes / s.boxes);
  EXPECT_GT(j["peak_resident_bytes"].get<double>(), 0);
  EXPECT_GE(j["address_space_bytes"].get<double>(), j["peak_resident_bytes"].get<double>() / 2);
  EXPECT_FALSE(j["limit_reached"].get<bool>());
}

TEST(PlanMemory, SearchStopsBeforeTheAddressSpaceLimit) {
  CMG_SKIP_IN_SHADOW_SANITIZER_BUILD();
  PlannerConfig c = config();
  // Less room than the reserve the search keeps for post-processing and the report (>= 64 MB).
  c.memory_limit = address_space_bytes() + (16u << 20);
  const PlanResult r = plan_rrt(*problem().oracle, problem().start, problem().goal, c);
  EXPECT_EQ(r.status, PlanStatus::kTimeout);
  EXPECT_NE(r.message.find("memory limit reached"), std::string::npos) << r.message;
  EXPECT_TRUE(r.stats.memory_limit_reached);
  EXPECT_TRUE(memory_json(r.stats)["limit_reached"].get<bool>());
  // Room enough: the same search runs to its iteration limit or the goal.
  c.memory_limit = address_space_bytes() + (1024u << 20);
  const PlanResult free_run = plan_rrt(*problem().oracle, problem().start, problem().goal, c);
  EXPECT_FALSE(free_run.stats.memory_limit_reached) << free_run.message;
  EXPECT_GT(free_run.stats.iterations, r.stats.iterations);
}

}  // namespace
}  // namespace cmg
