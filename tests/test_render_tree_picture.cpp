// The tree picture: nodes land where the orthographic views put them, in insertion-order colours.
#include <gtest/gtest.h>

#include "render/tree_picture.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

Pose at(double x, double y, double z) {
  Pose p;
  p.position = Eigen::Vector3d(x, y, z);
  return p;
}

TEST(TreePicture, NodesAppearInEachViewWhereTheyAreInInsertionOrderColours) {
  // Static cube [-1, 1]^3; a small moving cube centred on its own origin; nodes along +x and +y.
  const Mesh cube = test::box_mesh({-1, -1, -1}, {1, 1, 1});
  const Mesh part = test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  std::vector<Pose> nodes;
  for (int i = 0; i <= 20; ++i) nodes.push_back(at(1.5 + 0.1 * i, 0, 0));  // x from 1.5 to 3.5
  for (int i = 1; i <= 20; ++i) nodes.push_back(at(3.5, 0.1 * i, 0));      // then y up to 2
  const Pose goal = at(0, 2, 3);
  TreePictureConfig config;
  config.panel_size = 400;
  const RgbImage img = draw_tree_picture(cube, part, nodes, goal, config);
  ASSERT_EQ(img.width, 1200);
  ASSERT_GT(img.height, 400);
  // The framing box: x in [-1, 3.5], y in [-1, 2], z in [-1, 1] (the goal is marked, not framed),
  // side 4.5 x 1.08, centred. Pixel of world (a, b) in a view of axes (u, v):
  const double side = 4.5 * 1.08, scale = 399 / side;
  const Eigen::Vector3d centre(1.25, 0.5, 0.0);
  auto pixel = [&](int view, int u, int v, double a, double b) {
    const int px = static_cast<int>(std::floor((a - (centre[u] - side / 2)) * scale));
    const int py = static_cast<int>(std::floor(399 - (b - (centre[v] - side / 2)) * scale));
    return std::array<int, 2>{view * 400 + px, py};
  };
  auto colour = [&](std::array<int, 2> p) {
    const std::uint8_t* c = img.at(p[0], p[1]);
    return Rgb{c[0], c[1], c[2]};
  };
  // The static part's centre is grey in the top and front views.
  EXPECT_EQ(colour(pixel(0, 0, 1, 0, 0)), (Rgb{196, 205, 220}));
  EXPECT_EQ(colour(pixel(1, 0, 2, 0, 0)), (Rgb{196, 205, 220}));
  // The start: a green dot (drawn over the moving part) in every view.
  EXPECT_EQ(colour(pixel(0, 0, 1, 1.5, 0)), (Rgb{0, 150, 0}));
  EXPECT_EQ(colour(pixel(2, 1, 2, 0, 0)), (Rgb{0, 150, 0}));
  // A middle node (index 20 of 40: half-way, the ramp's teal) and the last node (yellow).
  EXPECT_EQ(colour(pixel(0, 0, 1, 3.5, 0)), (Rgb{33, 145, 140}));
  EXPECT_EQ(colour(pixel(0, 0, 1, 3.5, 2.0)), (Rgb{253, 231, 37}));
  // The goal: a red dot, in the top view where it lies, in the front view clamped to the edge.
  EXPECT_EQ(colour(pixel(0, 0, 1, 0, 2.0)), (Rgb{210, 0, 0}));
  // Empty space stays white.
  EXPECT_EQ(colour(pixel(0, 0, 1, 2.5, 1.5)), (Rgb{255, 255, 255}));
}

}  // namespace
}  // namespace cmg
