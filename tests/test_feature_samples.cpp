// Feature samples (crease vertices and edge points): exact counts and positions on a box, open
// edges, and the reason they exist: a corner pressed into a face is found at its true depth.
#include <gtest/gtest.h>

#include <cmath>

#include "models/surface_sampler.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

TEST(FeatureSamples, BoxHasItsCornersAndEdgePointsOnly) {
  const Mesh box = test::box_mesh({0, 0, 0}, {1, 2, 3});
  FeatureSampling c;
  c.edge_spacing = 0.3;
  const SurfaceSamples s = sample_features(box, c);
  // 8 corners; edges of length 1, 2, 3 (4 each) split into ceil(L / 0.3) pieces: 4, 7, 10.
  const std::size_t expected = 8 + 4 * (3 + 6 + 9);
  ASSERT_EQ(s.points.size(), expected);
  ASSERT_EQ(s.normals.size(), expected);
  int corners = 0;
  for (const auto& p : s.points) {
    // On an edge of the box: at least two coordinates at a bound (face diagonals are not creases).
    int at_bound = 0;
    const Eigen::Vector3f hi(1, 2, 3);
    for (int k = 0; k < 3; ++k)
      if (std::abs(p[k]) < 1e-6 || std::abs(p[k] - hi[k]) < 1e-6) ++at_bound;
    EXPECT_GE(at_bound, 2) << p.transpose();
    if (at_bound == 3) ++corners;
  }
  EXPECT_EQ(corners, 8);
  // Consecutive points along an edge are at most edge_spacing apart: the 3-long edge on x=y=0.
  std::vector<float> zs;
  for (const auto& p : s.points)
    if (std::abs(p.x()) < 1e-6 && std::abs(p.y()) < 1e-6) zs.push_back(p.z());
  std::sort(zs.begin(), zs.end());
  ASSERT_EQ(zs.size(), 11u);
  for (std::size_t i = 1; i < zs.size(); ++i) EXPECT_LE(zs[i] - zs[i - 1], 0.3 + 1e-6);
  // A corner's normal points out of the box, along the diagonal.
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (!s.points[i].isZero(1e-6)) continue;
    EXPECT_GT(s.normals[i].dot(Eigen::Vector3f(-1, -1, -1).normalized()), 0.99f);
  }
}

TEST(FeatureSamples, CreaseAngleSelectsEdgesAndOpenEdgesAlwaysCount) {
  // A smooth, finely divided sphere has no crease at 20 degrees but all edges at 0.
  const Mesh sphere = test::sphere_mesh({0, 0, 0}, 1.0, 48, 24);
  FeatureSampling c;
  c.crease_angle_deg = 20.0;
  EXPECT_TRUE(sample_features(sphere, c).points.empty());
  c.crease_angle_deg = 0.0;
  EXPECT_GT(sample_features(sphere, c).points.size(), sphere.vertices.size() / 2);
  // One open triangle: 3 corners and its 3 open edges.
  Mesh tri;
  tri.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.triangles = {{0, 1, 2}};
  c.crease_angle_deg = 60.0;
  c.edge_spacing = 0.5;
  // Edges 1, 1, sqrt 2 -> 1 + 1 + 2 interior points.
  EXPECT_EQ(sample_features(tri, c).points.size(), 3u + 4u);
  c.edge_spacing = 0.0;
  EXPECT_THROW(sample_features(tri, c), std::exception);
}

TEST(FeatureSamples, CornerPressedIntoAFaceIsFoundAtItsTrueDepth) {
  // A cube standing on one corner, pressed 0.004 into a slab. Area samples see almost nothing;
  // the feature points contain the corner, so the deepest exact value is the true depth.
  const Mesh slab = test::box_mesh({-1, -1, -0.2}, {1, 1, 0});
  const Mesh cube = test::box_mesh({-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1});
  const Eigen::Vector3d diag = Eigen::Vector3d(-1, -1, -1).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      Eigen::Quaterniond::FromTwoVectors(diag, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double depth = 0.004, half_diag = 0.1 * std::sqrt(3.0);
  pose.translation() = Eigen::Vector3d(0.1, 0.2, half_diag - depth);
  auto deepest = [&](const std::vector<Eigen::Vector3f>& pts) {
    double m = 1e9;
    for (const auto& p : pts)
      m = std::min(m, test::brute_signed_distance(slab, pose * p.cast<double>()));
    return m;
  };
  const SurfaceSamples area = sample_surface(cube, 2000, 5);
  EXPECT_GT(deepest(area.points), -0.5 * depth);  // the gap the features close
  const SurfaceSamples features = sample_features(cube, FeatureSampling{});
  EXPECT_NEAR(deepest(features.points), -depth, 1e-7);  // points are stored as float
}

}  // namespace
}  // namespace cmg
