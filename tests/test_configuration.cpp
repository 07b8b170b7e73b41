// The rpy chart: round trips and rotation derivatives against finite differences.
#include <gtest/gtest.h>

#include <random>

#include "planner/geometry/configuration.h"

namespace cmg {
namespace {

TEST(Configuration, RpyRoundTripAndConvention) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> a(-M_PI, M_PI), p(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (int n = 0; n < 1000; ++n) {
    const double r = a(rng), pi = p(rng), y = a(rng);
    const Eigen::Matrix3d R = rpy_to_rotation(r, pi, y);
    const Eigen::Vector3d back = rotation_to_rpy(R);
    EXPECT_NEAR(back[0], r, 1e-9);
    EXPECT_NEAR(back[1], pi, 1e-9);
    EXPECT_NEAR(back[2], y, 1e-9);
  }
  // R = Rz(yaw) Ry(pitch) Rx(roll): a pure yaw of 90 degrees maps x to y.
  EXPECT_TRUE((rpy_to_rotation(0, 0, M_PI / 2) * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((rpy_to_rotation(M_PI / 2, 0, 0) * Eigen::Vector3d::UnitY())
                  .isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_DOUBLE_EQ(wrap_angle(M_PI), -M_PI);
  EXPECT_NEAR(wrap_angle(3 * M_PI + 0.5), -M_PI + 0.5, 1e-12);
  // Gimbal lock still reproduces the rotation.
  const Eigen::Matrix3d lock = rpy_to_rotation(0.3, M_PI / 2, 0.2);
  const Eigen::Vector3d l = rotation_to_rpy(lock);
  EXPECT_TRUE(rpy_to_rotation(l[0], l[1], l[2]).isApprox(lock, 1e-9));
}

TEST(Configuration, RotationDerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> a(-3, 3);
  for (int n = 0; n < 100; ++n) {
    const double q[3] = {a(rng), a(rng) / 2, a(rng)};
    const auto d = rpy_rotation_derivatives(q[0], q[1], q[2]);
    for (int axis = 0; axis < 3; ++axis) {
      double hi[3] = {q[0], q[1], q[2]}, lo[3] = {q[0], q[1], q[2]};
      const double eps = 1e-6;
      hi[axis] += eps;
      lo[axis] -= eps;
      const Eigen::Matrix3d fd =
          (rpy_to_rotation(hi[0], hi[1], hi[2]) - rpy_to_rotation(lo[0], lo[1], lo[2])) / (2 * eps);
      EXPECT_LT((fd - d[axis]).norm(), 1e-8) << "axis " << axis;
    }
  }
}

TEST(Configuration, PoseConversionsRoundTrip) {
  Config q;
  q << 0.1, -0.2, 0.3, 2.5, -1.2, -3.0;
  const Config back = pose_to_config(config_to_pose(q));
  EXPECT_LT((back - q).norm(), 1e-9);
}

}  // namespace
}  // namespace cmg
