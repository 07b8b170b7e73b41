// The strict FCL certificate (planner/postprocess/path_certifier.h) against exact box geometry.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/postprocess/path_certifier.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using test::box_mesh;
using V = Eigen::Vector3d;

Pose at(double x, double y, double z, double yaw = 0.0) {
  Pose p;
  p.position = V(x, y, z);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, V::UnitZ()));
  return p;
}

// Static unit cube [-0.5, 0.5]^3, moving cube of half size 0.1 about its own origin.
struct Cubes {
  Mesh fixed = box_mesh(V(-0.5, -0.5, -0.5), V(0.5, 0.5, 0.5));
  Mesh moving = box_mesh(V(-0.1, -0.1, -0.1), V(0.1, 0.1, 0.1));
  PathCertifier certifier{fixed, moving};
};

TEST(PathCertifier, SeparatedBoxesCertifyWithTheirExactDistance) {
  Cubes c;
  EXPECT_NEAR(c.certifier.distance(at(1.0, 0, 0).isometry()), 0.4, 1e-12);
  EXPECT_FALSE(c.certifier.collides(at(1.0, 0, 0).isometry()));
  // A diagonal gap: from corner (0.5, 0.5, 0.5) to corner (0.9, 0.9, 0.9).
  EXPECT_NEAR(c.certifier.distance(at(1.0, 1.0, 1.0).isometry()), 0.4 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(c.certifier.moving_radius(), 0.1 * std::sqrt(3.0), 1e-15);
  const CertificationReport r = c.certifier.certify({at(1.0, 0, 0), at(1.0, 0.3, 0)}, {});
  EXPECT_TRUE(r.certified);
  EXPECT_EQ(r.poses, 2u);
  EXPECT_EQ(r.motions, 1u);
  EXPECT_EQ(r.colliding_poses + r.colliding_motions, 0u);
  EXPECT_NEAR(r.min_distance, 0.4, 1e-12);
  // A parallel motion at gap 0.4 and travel 0.3: settled at once by the bound, exactly
  // (0.4 + 0.4 - 0.3) / 2, with no check between the poses.
  EXPECT_EQ(r.continuous_motions, 1u);
  EXPECT_EQ(r.discrete_motions, 0u);
  EXPECT_NEAR(r.min_certified_bound, 0.25, 1e-12);
  EXPECT_EQ(r.collision_checks, 2u);
  EXPECT_EQ(r.distance_checks, 2u);
}

TEST(PathCertifier, TouchingAndOverlapFailAtTheExactThreshold) {
  Cubes c;
  // The moving cube's face is at x - 0.1; the static face at 0.5.
  for (double gap : {1e-3, 1e-6}) {
    EXPECT_NEAR(c.certifier.distance(at(0.6 + gap, 0, 0).isometry()), gap, 1e-12);
    EXPECT_TRUE(c.certifier.certify({at(0.6 + gap, 0, 0)}, {}).certified) << gap;
  }
  EXPECT_TRUE(c.certifier.collides(at(0.59, 0, 0).isometry()));
  const CertificationReport overlap = c.certifier.certify({at(0.59, 0, 0)}, {});
  EXPECT_FALSE(overlap.certified);
  EXPECT_EQ(overlap.colliding_poses, 1u);
  EXPECT_EQ(overlap.first_colliding_pose, 0);
  // Faces in contact (distance 0) are a contact in strict mode, whatever the boolean check says.
  EXPECT_FALSE(c.certifier.certify({at(0.6, 0, 0)}, {}).certified);
}

TEST(PathCertifier, MotionThroughThePartFailsWhileBothEndsAreFree) {
  Cubes c;
  const CertificationReport r = c.certifier.certify({at(-1.0, 0, 0), at(1.0, 0, 0)}, {});
  EXPECT_FALSE(r.certified);
  EXPECT_EQ(r.colliding_poses, 0u);  // both ends are 0.4 away
  EXPECT_EQ(r.colliding_motions, 1u);
  EXPECT_EQ(r.first_colliding_motion, 0);
  EXPECT_GT(r.first_collision_t, 0.2);  // the cubes overlap for x in (-0.6, 0.6)
  EXPECT_LT(r.first_collision_t, 0.8);
  // Passing beside the cube at gap 0.05 certifies (bisection, then the bound).
  const CertificationReport beside = c.certifier.certify({at(-1.0, 0.65, 0), at(1.0, 0.65, 0)}, {});
  EXPECT_TRUE(beside.certified);
  EXPECT_NEAR(beside.min_distance, std::sqrt(0.16 + 0.0025), 1e-9);  // at the ends
  EXPECT_GT(beside.distance_checks, 2u);
  EXPECT_EQ(beside.continuous_motions, 1u);
  EXPECT_GT(beside.min_certified_bound, 0.0);
  EXPECT_LE(beside.min_certified_bound, 0.05 + 1e-12);  // a bound never above the true distance
}

TEST(PathCertifier, RotationSweepingThroughAPostFails) {
  // A bar 1.2 long rotating about z by -45 -> +45 degrees (slerp through 0) next to a post at
  // x = 0.4: both ends are 0.3 away, the bar along x crosses the post.
  const Mesh post = box_mesh(V(0.35, -0.05, -0.5), V(0.45, 0.05, 0.5));
  const Mesh bar = box_mesh(V(-0.6, -0.02, -0.02), V(0.6, 0.02, 0.02));
  const PathCertifier certifier(post, bar);
  const double q = M_PI / 4;
  EXPECT_FALSE(certifier.collides(at(0, 0, 0, q).isometry()));
  EXPECT_FALSE(certifier.collides(at(0, 0, 0, -q).isometry()));
  EXPECT_TRUE(certifier.collides(at(0, 0, 0, 0).isometry()));
  const CertificationReport r = certifier.certify({at(0, 0, 0, -q), at(0, 0, 0, q)}, {});
  EXPECT_FALSE(r.certified);
  EXPECT_EQ(r.colliding_poses, 0u);
  EXPECT_EQ(r.colliding_motions, 1u);
  // The travel bound of a pure rotation is the largest vertex norm times the angle.
  EXPECT_NEAR(certifier.travel(at(0, 0, 0, -q), at(0, 0, 0, q)),
              std::sqrt(0.36 + 2 * 0.0004) * 2 * q, 1e-12);
  // Rotating away from the post by the same angle is free.
  EXPECT_TRUE(certifier.certify({at(0, 0, 0, q), at(0, 0, 0, 3 * q)}, {}).certified);
}

TEST(PathCertifier, TinyClearanceFallsBackToDiscreteChecksAtTheResolution) {
  Cubes c;
  CertifierConfig cc;
  cc.resolution = 1e-3;
  // Sliding along the face at gap 1e-5: the bound cannot settle 0.2 of travel, so the motion is
  // bisected down to the resolution and accepted on boolean checks there.
  const CertificationReport r =
      c.certifier.certify({at(0.60001, -0.1, 0), at(0.60001, 0.1, 0)}, cc);
  EXPECT_TRUE(r.certified);
  EXPECT_EQ(r.discrete_motions, 1u);
  EXPECT_GE(r.collision_checks, 2u + 0.2 / cc.resolution - 1);
  EXPECT_NEAR(r.min_certified_bound, 1e-5, 1e-9);
  // The same slide 1e-5 into the face fails at every pose.
  EXPECT_FALSE(c.certifier.certify({at(0.59999, -0.1, 0), at(0.59999, 0.1, 0)}, cc).certified);
}

TEST(PathCertifier, NestedStartIsNotCertified) {
  // The small cube inside the big one: no triangles meet, but the solids overlap.
  Cubes c;
  EXPECT_FALSE(c.certifier.collides(at(0, 0, 0).isometry()));
  const CertificationReport r = c.certifier.certify({at(0, 0, 0), at(0.1, 0, 0)}, {});
  EXPECT_TRUE(r.start_nested);
  EXPECT_FALSE(r.certified);
  // The big cube moving around the small one: nested the other way round.
  const PathCertifier swapped(c.moving, c.fixed);
  EXPECT_TRUE(swapped.certify({at(0, 0, 0)}, {}).start_nested);
  EXPECT_FALSE(c.certifier.certify({at(2, 0, 0)}, {}).start_nested);
}

}  // namespace
}  // namespace cmg
