// MuJoCo and FCL against analytic truth: a box sliding into a box and the peg pushed into the
// walls and floor of its hole by known offsets; both checkers must report the true signed depth.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "models/problem.h"
#include "sim/convex_decomposition.h"
#include "sim/fcl_check.h"
#include "sim/mjcf.h"
#include "sim/mujoco_scene.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Eigen::Vector3d;

// Both checkers for one pair of meshes (normalized units, moving part in its own frame).
struct Checkers {
  sim::Decomposition s, m;
  std::unique_ptr<sim::MujocoModel> model;
  std::unique_ptr<sim::MujocoKinematic> kin;
  std::unique_ptr<sim::FclChecker> fcl;

  Checkers(const Mesh& static_mesh, const Mesh& moving_mesh, const Pose& start) {
    const sim::DecompositionConfig c;
    s = sim::decompose(static_mesh, c);
    m = sim::decompose(moving_mesh, c);
    sim::measure_fidelity(static_mesh, s, c);
    sim::measure_fidelity(moving_mesh, m, c);
    const auto scene = sim::make_mjcf(s.pieces, m.pieces, start, 1.0, {}, "test");
    model = std::make_unique<sim::MujocoModel>(scene.xml);
    kin = std::make_unique<sim::MujocoKinematic>(*model);
    fcl = std::make_unique<sim::FclChecker>(static_mesh, moving_mesh, s.pieces, m.pieces);
  }
  double bulge() const { return s.fidelity.max_bulge + m.fidelity.max_bulge; }
};

Pose at(const Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  Pose pose;
  pose.position = p;
  pose.orientation = q;
  return pose;
}

TEST(SimCheckers, BoxSlidingIntoABoxHasTheTrueDepth) {
  const Mesh big = test::box_mesh({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const Mesh small = test::box_mesh({-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1});
  Checkers k(big, small, at({1, 0, 0}));
  // Turning the small box about x keeps its extent along x: the depth stays the overlap.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.5, Vector3d::UnitX()));
  for (const auto& q : {Eigen::Quaterniond::Identity(), turn})
    for (double overlap : {-0.015, -0.004, 0.0005, 0.003, 0.01, 0.03}) {
      const Pose pose = at({0.6 - overlap, 0.13, -0.21}, q);
      SCOPED_TRACE("overlap " + std::to_string(overlap));
      EXPECT_NEAR(k.fcl->check(pose.isometry()).value, -overlap, 1e-5);
      const sim::ContactSummary cs = k.kin->check(pose);
      ASSERT_GT(cs.contacts, 0);
      EXPECT_NEAR(cs.min_dist, -overlap, 1e-4);
      EXPECT_EQ(cs.penetrating > 0, overlap > 0);
    }
  // Beyond the margin MuJoCo reports nothing; FCL still measures.
  EXPECT_EQ(k.kin->check(at({0.65, 0, 0})).contacts, 0);
  EXPECT_NEAR(k.fcl->check(at({0.65, 0, 0}).isometry()).value, 0.05, 1e-6);
}

TEST(SimCheckers, PegInHoleAtKnownOffsets) {
  const NormalizedProblem n =
      normalize(load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json"));
  const double c = 0.01 * n.normalization.scale;  // clearance on the sides and below
  Checkers k(n.static_part, n.moving_part, n.start);
  EXPECT_LT(k.bulge(), 1e-9);  // flat faces: the pieces are exact
  struct Case {
    Vector3d shift;
    double truth;
  };
  // Sideways into a wall, into a corner (both walls equally: one of them must give), down onto
  // the floor; also with the peg half pulled out, where the wall pieces' centres are far below
  // the peg's (MuJoCo's own MPR reported 0.026 deep for a 0.01 gap there).
  const double up = 0.4 * n.normalization.scale;
  const std::vector<Case> cases = {
      {{0, 0, 0}, c},
      {{0.5 * c, 0, 0}, 0.5 * c},
      {{1.5 * c, 0, 0}, -0.5 * c},
      {{0, -3 * c, 0}, -2 * c},
      {{2 * c, 2 * c, 0}, -c},
      {{0, 0, -1.5 * c}, -0.5 * c},
      {{0, 0, -4 * c}, -3 * c},
      {{0, 0, up}, c},
      {{2.5 * c, 0, up}, -1.5 * c},
      {{0, 1.2 * c, up}, -0.2 * c},
  };
  for (const auto& cs : cases) {
    Pose pose = n.start;
    pose.position += cs.shift;
    SCOPED_TRACE("shift " + std::to_string(cs.shift.x()) + " " + std::to_string(cs.shift.y()) +
                 " " + std::to_string(cs.shift.z()));
    const sim::FclResult f = k.fcl->check(pose.isometry());
    EXPECT_NEAR(f.value, cs.truth, 1e-5);
    EXPECT_EQ(f.overlapping, cs.truth < 0);
    const sim::ContactSummary m = k.kin->check(pose);
    ASSERT_GT(m.contacts, 0);
    EXPECT_NEAR(m.min_dist, cs.truth, 1e-4);
  }
}

TEST(SimCheckers, RingOnRodClearanceAcrossManyPieces) {
  const NormalizedProblem n =
      normalize(load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json"));
  Checkers k(n.static_part, n.moving_part, n.start);
  EXPECT_GT(k.s.pieces.size(), 20u);
  EXPECT_GT(k.m.pieces.size(), 20u);
  // docs/puzzles.md: the aligned 96-gons leave c cos(pi / 96) between the meshes at the start.
  const double c = 0.01 * std::cos(M_PI / 96) * n.normalization.scale;
  const sim::FclResult f = k.fcl->check(n.start.isometry());
  EXPECT_FALSE(f.overlapping);
  EXPECT_NEAR(f.value, c, 1e-5);
  // MuJoCo sees the pieces, which may stick out by their bulge.
  const sim::ContactSummary m = k.kin->check(n.start);
  EXPECT_GT(m.contacts, 0);
  EXPECT_EQ(m.penetrating, 0);
  EXPECT_NEAR(m.min_dist, c, k.bulge() + 1e-4);
  // Pushed sideways by 3c the ring's hole sits 2c deep in the rod (curvature is second order).
  Pose pushed = n.start;
  pushed.position.y() += 3 * c;
  EXPECT_NEAR(k.fcl->check(pushed.isometry()).value, -2 * c, 2e-4 + k.bulge());
  EXPECT_NEAR(k.kin->check(pushed).min_dist, -2 * c, 2e-4 + k.bulge());
}

}  // namespace
}  // namespace cmg
