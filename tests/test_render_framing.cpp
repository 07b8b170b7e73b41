// Cameras framed on the parts (render/framing.h): on a path whose moving part goes far away,
// every strip panel and every sequence frame is filled by the parts where the fixed camera leaves
// them small; all cameras look the same way; a following camera moves smoothly.
#include <gtest/gtest.h>

#include <cmath>

#include "render/framing.h"
#include "render/render.h"
#include "tests/test_helpers.h"
#include "tests/test_render_fixture.h"

namespace cmg {
namespace {

// Pulled out of the hole, then far off (the assembled pair spans about 2 units), turned.
Path far_path() {
  const Problem& pr = test::render_problem().problem;
  Path path;
  path.poses.push_back(pr.start);
  Pose out = pr.start;
  out.position.z() = 1.9;
  path.poses.push_back(out);
  Pose far;
  far.position = {8.0, 5.0, 6.0};
  far.orientation = Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, 1, 0).normalized());
  path.poses.push_back(far);
  return path;
}

// Pulled out, then back and forth beside the block eight times: a camera framing each frame alone
// swings with the part.
Path zigzag_path() {
  Path path = far_path();
  path.poses.pop_back();
  for (int i = 0; i < 8; ++i) {
    Pose side = path.poses.back();
    side.position = {i % 2 ? -0.7 : 0.7, 0.3, 2.3};
    path.poses.push_back(side);
  }
  return path;
}

// A background neither part's shading comes near, so the parts' pixels are told apart exactly.
const std::array<std::uint8_t, 3> kGreen = {0, 255, 0};

RenderConfig plain_config(int width, int height) {
  RenderConfig c;
  c.width = width;
  c.height = height;
  c.labels = false;
  c.background_top = c.background_bottom = {0.0f, 1.0f, 0.0f};
  return c;
}

// The larger of the parts' box's width and height as parts of the frame's.
double span(const Eigen::AlignedBox2d& box, int width, int height) {
  if (box.isEmpty()) return 0;
  return std::max(box.sizes().x() / width, box.sizes().y() / height);
}

// Where the static part and the moving part at `pose` project through `camera`.
Eigen::AlignedBox2d projected_parts(const RenderCamera& camera, const Pose& pose) {
  const auto& n = test::render_problem().normalized;
  Eigen::AlignedBox2d box;
  for (const auto& v : n.static_part.vertices) box.extend(camera.project(v));
  const Eigen::Isometry3d moved = pose.isometry();
  for (const auto& v : n.moving_part.vertices) box.extend(camera.project(moved * v));
  return box;
}

// The parts' box in panel k of a one-row strip, without the separator line at its left edge.
Eigen::AlignedBox2d panel_parts(const RgbImage& strip, int k, int width, int height) {
  const int skip = k > 0 ? 1 : 0;
  Eigen::AlignedBox2d box =
      test::parts_box(strip, k * width + skip, 0, width - skip, height, kGreen);
  if (!box.isEmpty()) box.translate(Eigen::Vector2d(skip, 0));
  return box;
}

TEST(RenderFraming, StripPanelsAreFilledByThePartsWhereTheFixedCameraLeavesThemSmall) {
  const auto& p = test::render_problem();
  RenderConfig c = plain_config(320, 240);
  c.panels = 5;
  const StripResult follow = render_strip(p, far_path(), c, "");
  c.camera = CameraMode::fixed;
  const StripResult fixed = render_strip(p, far_path(), c, "");
  ASSERT_EQ(follow.panels.size(), 5u);
  ASSERT_EQ(fixed.panels.size(), 5u);
  const Eigen::Vector3d forward = fixed.panels[0].camera.forward();
  int small_fixed = 0;
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE("panel " + std::to_string(k));
    EXPECT_EQ(follow.panels[k].sample.fraction, fixed.panels[k].sample.fraction);
    const Eigen::AlignedBox2d box = panel_parts(follow.image, k, 320, 240);
    const Eigen::AlignedBox2d fixed_box = panel_parts(fixed.image, k, 320, 240);
    const double follow_span = span(box, 320, 240), fixed_span = span(fixed_box, 320, 240);
    std::printf("panel %d s=%.2f span follow %.3f fixed %.3f\n", k,
                follow.panels[k].sample.fraction, follow_span, fixed_span);
    // margin 1.08: the fit leaves 1/1.08 = 0.93 of the frame to the parts in one direction.
    EXPECT_GT(follow_span, 0.85);
    EXPECT_LT(follow_span, 0.95);
    EXPECT_NEAR(follow.panels[k].fill.span, follow_span, 0.02);  // what the strip reports
    EXPECT_NEAR(fixed.panels[k].fill.span, fixed_span, 0.02);
    small_fixed += fixed_span < 0.35;
    // The same view direction in every panel, and the pixels are where that camera puts them.
    const RenderCamera& camera = follow.panels[k].camera;
    EXPECT_LT((camera.forward() - forward).norm(), 1e-12);
    EXPECT_LT((camera.up() - fixed.panels[0].camera.up()).norm(), 1e-12);
    const Eigen::AlignedBox2d expected = projected_parts(camera, follow.panels[k].sample.pose);
    EXPECT_LT((expected.min() - box.min()).cwiseAbs().maxCoeff(), 2.0);
    EXPECT_LT((expected.max() - box.max()).cwiseAbs().maxCoeff(), 2.0);
    // Centred: as much room left as right (and above as below), within perspective's pull.
    EXPECT_LT(std::abs(box.center().x() - 160), 0.05 * 320);
    EXPECT_LT(std::abs(box.center().y() - 120), 0.05 * 240);
  }
  // The fixed camera frames the whole path: the pair near the block is a small part of it.
  EXPECT_GE(small_fixed, 2);

  // With labels the parts stay below the label box (22 rows at this height), where without
  // them they reach higher in some panel.
  c.camera = CameraMode::follow;
  c.labels = true;
  const StripResult labelled = render_strip(p, far_path(), c, "");
  const int band = text_size("0\n0", label_scale(240))[1] + 6 * label_scale(240);
  double top_without = 240;
  for (int k = 0; k < 5; ++k) {
    const Eigen::AlignedBox2d with =
        projected_parts(labelled.panels[k].camera, labelled.panels[k].sample.pose);
    EXPECT_GE(with.min().y(), band - 0.5) << "panel " << k;
    EXPECT_LE(with.max().y(), 240.5) << "panel " << k;
    EXPECT_GT(labelled.panels[k].fill.span, 0.8) << "panel " << k;
    top_without =
        std::min(top_without,
                 projected_parts(follow.panels[k].camera, follow.panels[k].sample.pose).min().y());
  }
  EXPECT_LT(top_without, band - 4);
}

// Eye positions of a sequence's cameras.
std::vector<Eigen::Vector3d> eyes(const std::vector<RenderCamera>& cameras) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& c : cameras) out.push_back(c.eye());
  return out;
}

// Largest distance a vertex of the moving part travels between consecutive frames.
double largest_vertex_step(const std::vector<PathSample>& samples,
                           const std::vector<std::size_t>& frames) {
  double step = 0;
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const Eigen::Isometry3d a = samples[frames[k - 1]].pose.isometry();
    const Eigen::Isometry3d b = samples[frames[k]].pose.isometry();
    for (const auto& v : test::render_problem().normalized.moving_part.vertices)
      step = std::max(step, (a * v - b * v).norm());
  }
  return step;
}

TEST(RenderFraming, SequenceFramesStayFilledAndTheFollowingCameraMovesSmoothly) {
  const auto dir = test::scratch_dir("render_framing_sequence");
  const auto& p = test::render_problem();
  RenderConfig c = plain_config(160, 120);
  c.shadows = false;
  c.msaa = 0;
  SequenceConfig s;
  s.dir = dir / "follow";
  // A fifth of the frames and of the rate: the window reaches as far along the path (0.3 units
  // either side) as at the defaults (step 0.01, 30 frames/s).
  s.step = 0.05;
  s.fps = 6;
  const SequenceResult follow = render_sequence(p, far_path(), c, s);
  c.camera = CameraMode::fixed;
  s.dir = dir / "fixed";
  const SequenceResult fixed = render_sequence(p, far_path(), c, s);
  ASSERT_GT(follow.frames, 100u);
  ASSERT_EQ(follow.frames, fixed.frames);
  double least_follow = 1, least_fixed = 1;
  for (std::size_t k = 0; k < follow.frames; ++k) {
    const double a =
        span(test::parts_box(read_png(follow.files[k]), 0, 0, 160, 120, kGreen), 160, 120);
    const double b =
        span(test::parts_box(read_png(fixed.files[k]), 0, 0, 160, 120, kGreen), 160, 120);
    least_follow = std::min(least_follow, a);
    least_fixed = std::min(least_fixed, b);
  }
  std::printf("least span follow %.3f fixed %.3f over %zu frames\n", least_follow, least_fixed,
              follow.frames);
  EXPECT_GT(least_follow, 0.7);
  EXPECT_LT(least_fixed, 0.35);

  // The camera moves no faster than the fit's bounds can change: with tangents t = 0.29 (35
  // degrees over 1.08) a vertex step d moves the eye by at most d sqrt(1 + t^2) / t = 3.6 d in
  // depth and about d across.
  c.camera = CameraMode::follow;
  const auto samples = sample_path(p, far_path(), s.step, s.max_rotation, false);
  std::vector<std::size_t> frames(samples.size());
  for (std::size_t i = 0; i < frames.size(); ++i) frames[i] = i;
  const auto path_eyes = eyes(sequence_cameras(p, samples, frames, c, s));
  const double vertex_step = largest_vertex_step(samples, frames);
  double eye_step = 0;
  for (std::size_t k = 1; k < path_eyes.size(); ++k)
    eye_step = std::max(eye_step, (path_eyes[k] - path_eyes[k - 1]).norm());
  std::printf("eye step %.4f vertex step %.4f\n", eye_step, vertex_step);
  EXPECT_LT(eye_step, 4.0 * vertex_step);
}

TEST(RenderFraming, FollowingCameraDoesNotSwingWithABackAndForthMotion) {
  const auto& p = test::render_problem();
  const RenderConfig c = plain_config(160, 120);
  SequenceConfig s;
  s.step = 0.05;
  const auto samples = sample_path(p, zigzag_path(), s.step, s.max_rotation, false);
  std::vector<std::size_t> frames(samples.size());
  for (std::size_t i = 0; i < frames.size(); ++i) frames[i] = i;
  auto travel = [](const std::vector<Eigen::Vector3d>& e) {
    double sum = 0;
    for (std::size_t k = 1; k < e.size(); ++k) sum += (e[k] - e[k - 1]).norm();
    return sum;
  };
  const auto smooth = sequence_cameras(p, samples, frames, c, s);
  s.follow_seconds = 0;  // each frame fitted alone
  const auto alone = sequence_cameras(p, samples, frames, c, s);
  const double smooth_travel = travel(eyes(smooth)), alone_travel = travel(eyes(alone));
  std::printf("eye travel smooth %.3f alone %.3f (%zu frames)\n", smooth_travel, alone_travel,
              frames.size());
  EXPECT_LT(smooth_travel, 0.4 * alone_travel);
  // Both keep every frame's parts in the picture.
  for (std::size_t k = 0; k < frames.size(); ++k) {
    for (const auto* cameras : {&smooth, &alone}) {
      const Eigen::AlignedBox2d box = projected_parts((*cameras)[k], samples[k].pose);
      ASSERT_GE(box.min().minCoeff(), -0.5) << "frame " << k;
      ASSERT_LE(box.max().x(), 160.5) << "frame " << k;
      ASSERT_LE(box.max().y(), 120.5) << "frame " << k;
    }
  }
}

}  // namespace
}  // namespace cmg
