// The "disassembled" goal test: hull disjointness against the exact separating-axis test of two
// boxes, non-convex parts whose hulls overlap, bounding-box containment, and `plan --goal-test`.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"
#include "planner/postprocess/path_tools.h"
#include "planner/search/disassembly_test.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// Exact overlap of two oriented boxes (centre, rotation, half sizes): the 15-axis SAT.
bool boxes_overlap(const Eigen::Vector3d& ca, const Eigen::Matrix3d& ra, const Eigen::Vector3d& ha,
                   const Eigen::Vector3d& cb, const Eigen::Matrix3d& rb,
                   const Eigen::Vector3d& hb) {
  std::vector<Eigen::Vector3d> axes;
  for (int i = 0; i < 3; ++i) {
    axes.push_back(ra.col(i));
    axes.push_back(rb.col(i));
    for (int j = 0; j < 3; ++j) axes.push_back(ra.col(i).cross(rb.col(j)));
  }
  const Eigen::Vector3d d = cb - ca;
  for (const auto& axis : axes) {
    if (axis.norm() < 1e-9) continue;
    const Eigen::Vector3d n = axis.normalized();
    double pa = 0, pb = 0;
    for (int i = 0; i < 3; ++i) {
      pa += ha[i] * std::abs(n.dot(ra.col(i)));
      pb += hb[i] * std::abs(n.dot(rb.col(i)));
    }
    if (std::abs(n.dot(d)) > pa + pb) return false;
  }
  return true;
}

TEST(Disassembly, HullsDisjointMatchesTheSeparatingAxisTestOnBoxes) {
  const Eigen::Vector3d ha(0.5, 0.3, 0.2), hb(0.25, 0.4, 0.1);
  const DisassemblyTest test(test::box_mesh(-ha, ha), test::box_mesh(-hb, hb));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int disjoint = 0, overlapping = 0, skipped = 0;
  for (int n = 0; n < 3000; ++n) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    // Skip near-touching poses, where the answer hangs on tolerances: shrink and grow B by 1e-6.
    const bool grown =
        boxes_overlap({0, 0, 0}, Eigen::Matrix3d::Identity(), ha, pose.translation(),
                      pose.linear(), hb + Eigen::Vector3d::Constant(1e-6));
    const bool shrunk =
        boxes_overlap({0, 0, 0}, Eigen::Matrix3d::Identity(), ha, pose.translation(),
                      pose.linear(), hb - Eigen::Vector3d::Constant(1e-6));
    if (grown != shrunk) {
      ++skipped;
      continue;
    }
    EXPECT_EQ(test.hulls_disjoint(pose), !grown) << "pose " << n;
    (grown ? overlapping : disjoint)++;
  }
  // Both outcomes must be exercised, or the comparison proves nothing.
  EXPECT_GT(disjoint, 300);
  EXPECT_GT(overlapping, 300);
  EXPECT_LT(skipped, 10);
}

TEST(Disassembly, OverlappingHullsOfSeparateNonConvexPartsAreNotDisassembled) {
  // A "C" of three boxes (open towards +x) and a cube in its mouth: the meshes are apart, the
  // hulls are not. Moved out of the mouth along +x, it is disassembled.
  const Mesh c =
      test::merged_mesh(test::merged_mesh(test::box_mesh({-1, -1, -0.2}, {-0.8, 1, 0.2}),
                                          test::box_mesh({-0.8, 0.8, -0.2}, {1, 1, 0.2})),
                        test::box_mesh({-0.8, -1, -0.2}, {1, -0.8, 0.2}));
  const DisassemblyTest test(c, test::box_mesh({-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1}));
  Eigen::Isometry3d inside = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(test.hulls_disjoint(inside));
  EXPECT_TRUE(test.box_contains(inside));
  EXPECT_FALSE(test.disassembled(inside));
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = Eigen::Vector3d(1.2, 0, 0);
  EXPECT_TRUE(test.disassembled(out));
  out.translation() = Eigen::Vector3d(1.09, 0, 0);  // 0.01 from the C's tips, hull x max = 1
  EXPECT_FALSE(test.hulls_disjoint(out));
  out.translation() = Eigen::Vector3d(1.11, 0, 0);
  EXPECT_TRUE(test.hulls_disjoint(out));
}

TEST(Disassembly, BoundingBoxContainmentBlocksTheTestEvenWithDisjointHulls) {
  // A thin diagonal rod: its hull is thin, its bounding box is the whole cube [0, 1]^3.
  Mesh rod = test::box_mesh({-0.02, -0.02, 0}, {0.02, 0.02, 1.6});
  Eigen::Matrix3d r = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                                         Eigen::Vector3d(1, 1, 1))
                          .toRotationMatrix();
  for (auto& v : rod.vertices) v = r * v;
  const DisassemblyTest test(rod, test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}));
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.7, 0.15, 0.15);  // inside the rod's box, off the rod
  EXPECT_TRUE(test.hulls_disjoint(pose));
  EXPECT_TRUE(test.box_contains(pose));
  EXPECT_FALSE(test.disassembled(pose));
  pose.translation() = Eigen::Vector3d(0.7, -0.3, 0.15);  // out of the box in y
  EXPECT_TRUE(test.disassembled(pose));
}

int run(const std::string& args) {
  const int status = std::system((std::string(CMG_EXE) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Disassembly, PlanStopsAtTheFirstDisassembledPoseAndThePathRevalidates) {
  const auto dir = test::scratch_dir("plan_disassembled");
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  const std::string common = " --sdf-resolution 128 --no-cache --quiet --time-limit 120 --seed 1";
  ASSERT_EQ(run("plan " + problem + common + " --goal-test disassembled --out " +
                (dir / "d").string()),
            0);
  std::ifstream in(dir / "d" / "peg_in_hole.path.json");
  const auto report = nlohmann::json::parse(in);
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_EQ(report["message"], "disassembled");
  EXPECT_EQ(report["parameters"]["goal_test"], "disassembled");

  SetupConfig sc;
  sc.sdf.resolution = 128;
  PreparedProblem p = prepare_problem(load_problem(problem), sc);
  const DisassemblyTest test(p.normalized.static_part, p.normalized.moving_part);
  const auto& norm = p.normalized.normalization;
  std::vector<Pose> poses;
  for (const auto& pose : read_path(dir / "d" / "peg_in_hole.path").poses)
    poses.push_back(norm.to_normalized(pose));
  ASSERT_GE(poses.size(), 2u);
  EXPECT_LT((poses.front().position - p.normalized.start.position).norm(), 1e-9);
  EXPECT_FALSE(test.disassembled(poses.front().isometry()));
  EXPECT_TRUE(test.disassembled(poses.back().isometry()));
  EXPECT_GT((poses.back().position - p.normalized.goal.position).norm(), 0.1);
  const Revalidation rv = revalidate(poses, *p.oracle, 0.0005);
  EXPECT_TRUE(rv.valid) << "min clearance " << rv.min_clearance;
  // Unknown tests are refused, and the OMPL baselines plan to the goal pose only.
  EXPECT_EQ(run("plan " + problem + common + " --goal-test nearby --out " + (dir / "x").string()),
            2);
  // (Without OMPL built, RRTConnect is an unknown planner: also exit code 2.)
  EXPECT_EQ(run("plan " + problem + common + " --planner RRTConnect --goal-test disassembled" +
                " --out " + (dir / "x").string()),
            2);
}

}  // namespace
}  // namespace cmg
