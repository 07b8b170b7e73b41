// OMPL baselines over the clearance oracle: each planner solves an easy problem with a path of
// certified chart edges, invalid start/goal, interruption, seed determinism, planner names.
#include <gtest/gtest.h>

#include "models/error.h"
#include "models/surface_sampler.h"
#include "planner/search/ompl_baselines.h"
#include "planner/search/state_validity.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// A small box has to go around a static box; the goal lies outside the default workspace, so
// the translation bounds must be widened to contain it.
struct EasyProblem {
  std::shared_ptr<const SdfGrid> static_sdf, moving_sdf;
  std::unique_ptr<ClearanceOracle> oracle;
  Config start, goal;
  EasyProblem() {
    const Mesh fixed = test::box_mesh({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
    const Mesh part = test::box_mesh({-0.06, -0.04, -0.04}, {0.06, 0.04, 0.04});
    SdfGridConfig c;
    c.resolution = 64;
    c.padding = 0.2;
    static_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(fixed, c));
    moving_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(part, c));
    oracle = std::make_unique<ClearanceOracle>(static_sdf, sample_surface(part, 1500, 3).points,
                                               OracleConfig{}, moving_sdf,
                                               sample_surface(fixed, 1500, 4).points);
    start << -0.7, 0.0, 0.0, 0.0, 0.0, 0.0;
    goal << 1.4, 0.0, 0.0, 0.3, -0.2, 1.0;
  }
};

const EasyProblem& easy() {
  static const EasyProblem p;
  return p;
}

PlannerConfig config_for(const std::string& planner, std::uint64_t seed = 7) {
  PlannerConfig c;
  c.planner = planner;
  c.seed = seed;
  c.time_limit = 10.0;
  return c;
}

class OmplPlanner : public ::testing::TestWithParam<std::string> {};

TEST_P(OmplPlanner, SolvesAnEasyProblemWithCertifiedChartEdges) {
  const EasyProblem& p = easy();
  const PlanResult r = plan_ompl(*p.oracle, p.start, p.goal, config_for(GetParam()));
  ASSERT_EQ(r.status, PlanStatus::kExactSolution) << r.message;
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_EQ(r.path.front(), p.start);
  EXPECT_EQ(r.path.back(), p.goal);
  const StateValidity sv(*p.oracle);
  const double resolution = config_for(GetParam()).path_resolution;
  for (std::size_t i = 1; i < r.path.size(); ++i) {
    ASSERT_TRUE(sv.edge_valid(r.path[i - 1], r.path[i])) << "edge " << i << " of " << r.path.size();
    ASSERT_LE(sv.displacement(r.path[i - 1], r.path[i]), resolution) << "edge " << i;
  }
  // The straight chart edge is blocked by the static box, so the path must have gone around it.
  EXPECT_FALSE(sv.edge_valid(p.start, p.goal));
  EXPECT_GT(r.stats.nodes, 1u);
  EXPECT_GT(r.stats.search_seconds, 0.0);
  EXPECT_LT(r.stats.search_seconds, 10.0);
}

INSTANTIATE_TEST_SUITE_P(AllPlanners, OmplPlanner,
                         ::testing::Values("RRTConnect", "BKPIECE1", "PRMstar", "BITstar"));

TEST(OmplBaselines, InvalidStartAndGoalReportThePenetration) {
  const EasyProblem& p = easy();
  const Config inside = Config::Zero();  // the part's centre in the middle of the static box
  PlanResult r = plan_ompl(*p.oracle, inside, p.goal, config_for("RRTConnect"));
  EXPECT_EQ(r.status, PlanStatus::kInvalidStart);
  EXPECT_NE(r.message.find("penetration"), std::string::npos) << r.message;
  EXPECT_TRUE(r.path.empty());
  r = plan_ompl(*p.oracle, p.start, inside, config_for("BITstar"));
  EXPECT_EQ(r.status, PlanStatus::kInvalidGoal);
  EXPECT_NE(r.message.find("penetration"), std::string::npos) << r.message;
}

TEST(OmplBaselines, InterruptStopsTheSearch) {
  const EasyProblem& p = easy();
  const std::atomic<bool> stop{true};
  const PlanResult r = plan_ompl(*p.oracle, p.start, p.goal, config_for("PRMstar"), &stop);
  EXPECT_EQ(r.status, PlanStatus::kAbort) << r.message;
  EXPECT_TRUE(r.path.empty());
  EXPECT_LT(r.stats.search_seconds, 1.0);
}

TEST(OmplBaselines, RRTConnectIsDeterministicForASeed) {
  const EasyProblem& p = easy();
  const PlanResult a = plan_ompl(*p.oracle, p.start, p.goal, config_for("RRTConnect", 11));
  const PlanResult b = plan_ompl(*p.oracle, p.start, p.goal, config_for("RRTConnect", 11));
  const PlanResult c = plan_ompl(*p.oracle, p.start, p.goal, config_for("RRTConnect", 12));
  ASSERT_EQ(a.status, PlanStatus::kExactSolution);
  ASSERT_EQ(c.status, PlanStatus::kExactSolution);
  EXPECT_EQ(a.path, b.path);
  EXPECT_EQ(a.stats.nodes, b.stats.nodes);
  EXPECT_NE(a.path, c.path);
}

TEST(OmplBaselines, PlannerNames) {
  const std::vector<std::string> names = ompl_planner_names();
  EXPECT_EQ(names, (std::vector<std::string>{"RRTConnect", "BKPIECE1", "PRMstar", "BITstar"}));
  for (const auto& n : names) EXPECT_TRUE(is_ompl_planner(n)) << n;
  for (const char* n : {"cmg", "trrrt", "rrt", "rrtconnect", "kBITstar", ""})
    EXPECT_FALSE(is_ompl_planner(n)) << n;
  const EasyProblem& p = easy();
  EXPECT_THROW(plan_ompl(*p.oracle, p.start, p.goal, config_for("cmg")), InputError);
  PlannerConfig bad = config_for("RRTConnect");
  bad.time_limit = 0;
  EXPECT_THROW(plan_ompl(*p.oracle, p.start, p.goal, bad), InputError);
}

}  // namespace
}  // namespace cmg
