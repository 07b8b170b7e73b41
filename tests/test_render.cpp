// Frame strips and sequences: size and panel count, no blank panel, the moving part drawn where
// its pose projects through the camera, determinism, sequence files.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>

#include "models/error.h"
#include "render/render.h"
#include "render/scene_renderer.h"
#include "tests/test_helpers.h"
#include "tests/test_render_fixture.h"

namespace cmg {
namespace {

RenderConfig small_config() {
  RenderConfig c;
  c.width = 400;  // 2:1, so a wrong horizontal field of view shows
  c.height = 200;
  c.panels = 5;
  return c;
}

TEST(RenderStrip, HasTheRequestedSizeAndPanelsAndNoBlankPanel) {
  const auto dir = test::scratch_dir("render_strip_size");
  const RenderConfig c = small_config();
  const StripResult r =
      render_strip(test::render_problem(), test::render_path(), c, dir / "strip.png");
  const RgbImage png = read_png(dir / "strip.png");
  EXPECT_EQ(png.width, 5 * 400);
  EXPECT_EQ(png.height, 200);
  ASSERT_EQ(r.panels.size(), 5u);
  EXPECT_EQ(png.pixels, r.image.pixels);  // the file holds what was rendered

  EXPECT_EQ(r.panels.front().kind, PanelKind::start);
  EXPECT_DOUBLE_EQ(r.panels.front().sample.fraction, 0.0);
  EXPECT_EQ(r.panels.back().kind, PanelKind::goal);
  EXPECT_DOUBLE_EQ(r.panels.back().sample.fraction, 1.0);
  int tight = 0;
  for (std::size_t k = 0; k < r.panels.size(); ++k) {
    if (k) {
      EXPECT_GT(r.panels[k].sample.fraction, r.panels[k - 1].sample.fraction);
    }
    if (r.panels[k].kind == PanelKind::tight) {
      ++tight;
      EXPECT_LT(r.panels[k].sample.clearance, 0.015);  // 3 delta
      EXPECT_NE(r.panels[k].label.find("TIGHT"), std::string::npos);
    }
  }
  EXPECT_GE(tight, 1);  // the peg is in the hole for the first ~30% of the path

  for (int k = 0; k < 5; ++k) {
    const test::Blob moving = test::find_colour(png, k * 400, 0, 400, 200, c.moving_rgba);
    const test::Blob fixed = test::find_colour(png, k * 400, 0, 400, 200, c.static_rgba);
    EXPECT_GT(moving.count, 100u) << "panel " << k;
    EXPECT_GT(fixed.count, 300u) << "panel " << k;
    int label = 0;  // white text on the dark box in the top-left corner
    for (int y = 0; y < 20; ++y)
      for (int x = k * 400; x < k * 400 + 120; ++x)
        label += png.at(x, y)[0] == 255 && png.at(x, y)[2] == 255;
    EXPECT_GT(label, 30) << "panel " << k;
  }

  RenderConfig grid = c;
  grid.panels = 4;
  grid.columns = 2;
  const StripResult g = render_strip(test::render_problem(), test::render_path(), grid, "");
  EXPECT_EQ(g.image.width, 800);
  EXPECT_EQ(g.image.height, 400);
  EXPECT_EQ(g.panels.size(), 4u);
}

// Each panel's camera (per panel by default, one for all with CameraMode::fixed) is what MuJoCo
// draws with.
TEST(RenderStrip, MovingPartAppearsWherePoseProjects) {
  for (const CameraMode mode : {CameraMode::follow, CameraMode::fixed}) {
    SCOPED_TRACE(mode == CameraMode::follow ? "follow" : "fixed");
    RenderConfig c = small_config();
    c.width = 560;  // more pixels a unit: a tighter test
    c.height = 280;
    c.camera = mode;
    const auto& p = test::render_problem();
    const StripResult r = render_strip(p, test::render_path(), c, "");
    double r_moving = 0;
    for (const auto& v : p.normalized.moving_part.vertices) r_moving = std::max(r_moving, v.norm());
    const double block_top = p.normalized.static_part.bounds().max().z();
    std::vector<double> worst_wrong(4, 0.0);
    for (int k = 0; k < 5; ++k) {
      const RenderCamera& camera = r.panels[k].camera;
      if (mode == CameraMode::fixed) {
        EXPECT_EQ(camera.lookat, r.panels[0].camera.lookat);
        EXPECT_EQ(camera.distance, r.panels[0].camera.distance);
      }
      // Plausible camera mistakes: each must move some panel's projection out of tolerance.
      std::vector<RenderCamera> wrong(4, camera);
      wrong[0].azimuth += 30;
      wrong[1].elevation = -wrong[1].elevation;
      wrong[2].fovy = 45;  // MuJoCo's default instead of the configured one
      wrong[3].distance *= 1.15;
      const Eigen::Vector3d centre = r.panels[k].sample.pose.position;
      const Eigen::Vector2d expected = camera.project(centre);
      const double projected_radius =
          (camera.project(centre + r_moving * camera.up()) - expected).norm();
      const test::Blob blob =
          test::find_colour(r.image, k * c.width, 0, c.width, c.height, c.moving_rgba);
      ASSERT_GT(blob.count, 50u) << "panel " << k;
      const double error = (blob.centroid - expected).norm();
      // Out of the hole the part is whole in view: only perspective moves the centroid, by a
      // part of the projected radius that grows with the part's size over its depth (0.06 at
      // the fixed camera's 0.07, 0.12 at the closest panel camera's 0.14). In the hole the block
      // hides its lower part, but what shows is still within its outline.
      const bool free = centre.z() - r_moving > block_top;
      const double depth = (centre - camera.eye()).dot(camera.forward());
      const double tolerance =
          free ? 0.85 * r_moving / depth * projected_radius + 1.0 : projected_radius;
      EXPECT_LT(error, tolerance) << "panel " << k << " centroid " << blob.centroid.transpose()
                                  << " expected " << expected.transpose();
      // A wrong pose (the next panel's) or a wrong camera would not pass.
      if (free) {
        // The whole outline: the projected vertices' box within about a pixel of the pixels'.
        Eigen::AlignedBox2d outline;
        const Eigen::Isometry3d pose = r.panels[k].sample.pose.isometry();
        for (const auto& v : p.normalized.moving_part.vertices)
          outline.extend(camera.project(pose * v));
        EXPECT_LT((outline.min() - blob.box.min()).cwiseAbs().maxCoeff(), 1.5) << "panel " << k;
        EXPECT_LT((outline.max() - blob.box.max()).cwiseAbs().maxCoeff(), 1.5) << "panel " << k;
        for (std::size_t i = 0; i < wrong.size(); ++i)
          worst_wrong[i] = std::max(worst_wrong[i],
                                    (blob.centroid - wrong[i].project(centre)).norm() / tolerance);
        const Eigen::Vector3d other = r.panels[(k + 1) % 5].sample.pose.position;
        EXPECT_GT((blob.centroid - camera.project(other)).norm(), tolerance) << "panel " << k;
      }
    }
    for (std::size_t i = 0; i < worst_wrong.size(); ++i)
      EXPECT_GT(worst_wrong[i], 1.0) << "camera " << i;
  }
}

// Panel choice on made-up samples: the tightest pose of two passages, and the free moves
// between them where the middle of a gap falls on a (less) tight stretch.
TEST(RenderStrip, PanelsShowThePassagesAndTheFreeMovesBetween) {
  std::vector<PathSample> samples(101);
  for (int i = 0; i <= 100; ++i) {
    PathSample& s = samples[i];
    s.fraction = i / 100.0;
    s.source_index = i;
    s.clearance = 0.5;
    if (i >= 15 && i <= 38) s.contacts = i == 20 ? 10 : 5;  // passage 1, tightest at 0.20
    if (i >= 45 && i <= 62) s.contacts = i == 52 ? 8 : 4;   // passage 2, tightest at 0.52
    if (i >= 70 && i <= 79) s.clearance = 0.001;            // a narrow stretch, no contact
  }
  const auto panels = choose_panels(samples, 6, 0.01, 1.0);
  ASSERT_EQ(panels.size(), 6u);
  std::vector<int> at;
  for (const auto& p : panels) at.push_back(static_cast<int>(std::lround(p.sample.source_index)));
  // start, tight 0.20, spread (the middle of 0.20-0.52 is 0.36, in passage 1: the nearest free
  // pose 0.39), tight 0.52, spread (the middle of 0.52-1 is 0.76, narrow: the nearest free pose
  // 0.80), goal. The middles alone would be two more tight poses.
  EXPECT_EQ(at, (std::vector<int>{0, 20, 39, 52, 80, 100}));
  const std::vector<PanelKind> kinds = {PanelKind::start, PanelKind::tight,  PanelKind::spread,
                                        PanelKind::tight, PanelKind::spread, PanelKind::goal};
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ(panels[k].kind, kinds[k]) << k;
  EXPECT_NE(panels[1].label.find("10 contacts"), std::string::npos) << panels[1].label;
}

TEST(RenderStrip, SameInputRendersTheSameImage) {
  RenderConfig c = small_config();
  c.panels = 3;
  const StripResult a = render_strip(test::render_problem(), test::render_path(), c, "");
  const StripResult b = render_strip(test::render_problem(), test::render_path(), c, "");
  ASSERT_EQ(a.image.pixels.size(), b.image.pixels.size());
  EXPECT_TRUE(a.image.pixels == b.image.pixels);
  EXPECT_EQ(encode_png(a.image), encode_png(b.image));
  c.azimuth += 1;  // and a different camera does change it
  const StripResult d = render_strip(test::render_problem(), test::render_path(), c, "");
  EXPECT_FALSE(a.image.pixels == d.image.pixels);
}

TEST(RenderFrame, LargerThanMujocoDefaultOffscreenSize) {
  RenderConfig c;
  c.width = 1600;
  c.height = 900;
  c.msaa = 0;
  const auto& p = test::render_problem();
  SceneRenderer renderer(p.normalized.static_part, p.normalized.moving_part,
                         frame_camera({0, 0, 0}, 1.0, c), c);
  RgbImage img;
  renderer.render(p.normalized.start, img);
  ASSERT_EQ(img.width, 1600);
  ASSERT_EQ(img.height, 900);
  EXPECT_GT(test::find_colour(img, 0, 0, 1600, 900, c.moving_rgba).count, 1000u);
  // Bottom-right quarter has the block (frames are not cut at 640x480).
  EXPECT_GT(test::find_colour(img, 800, 450, 800, 450, c.static_rgba).count, 1000u);
}

// A frame with more contact markers than the scene first holds (2000) draws all of them: with
// 3000 markers on one point and one more elsewhere, the image around that one is the image of
// two markers, one on each point.
TEST(RenderFrame, DrawsEveryContactMarker) {
  RenderConfig c;
  c.width = 320;
  c.height = 240;
  c.msaa = 0;
  const auto& p = test::render_problem();
  const RenderCamera camera = frame_camera({0, 0, 0}, 1.0, c);
  SceneRenderer renderer(p.normalized.static_part, p.normalized.moving_part, camera, c);
  const Eigen::Vector3f a(0.0f, 0.0f, 0.95f), last(0.5f, 0.0f, 0.9f);
  std::vector<Eigen::Vector3f> many(3000, a);
  many.push_back(last);
  RgbImage crowded, plain, none;
  renderer.render(p.normalized.start, crowded, many);
  renderer.render(p.normalized.start, plain, {a, last});
  renderer.render(p.normalized.start, none, {a});
  const Eigen::Vector2d at = camera.project(last.cast<double>());
  int shows = 0, differs = 0;
  for (int y = static_cast<int>(at.y()) - 6; y <= static_cast<int>(at.y()) + 6; ++y)
    for (int x = static_cast<int>(at.x()) - 6; x <= static_cast<int>(at.x()) + 6; ++x)
      for (int k = 0; k < 3; ++k) {
        shows += plain.at(x, y)[k] != none.at(x, y)[k];
        differs += crowded.at(x, y)[k] != plain.at(x, y)[k];
      }
  EXPECT_GT(shows, 0) << "the marker is not in view";
  EXPECT_EQ(differs, 0);
}

TEST(RenderSequence, WritesEveryKthPoseAsNumberedPngs) {
  const auto dir = test::scratch_dir("render_sequence");
  RenderConfig c;
  c.width = 160;
  c.height = 120;
  c.encode_threads = 2;
  SequenceConfig s;
  s.dir = dir / "frames";
  s.every = 7;
  s.step = 0.05;
  std::filesystem::create_directories(s.dir);
  write_png(RgbImage(4, 4), s.dir / "frame_99999.png");  // stale, from a longer run
  const auto& p = test::render_problem();
  const auto samples = sample_path(p, test::render_path(), s.step, s.max_rotation, false);
  const SequenceResult r = render_sequence(p, test::render_path(), c, s);
  const std::size_t expected = (samples.size() - 1) / 7 + 1 + ((samples.size() - 1) % 7 != 0);
  EXPECT_EQ(r.frames, expected);
  ASSERT_EQ(r.files.size(), r.frames);
  EXPECT_FALSE(std::filesystem::exists(s.dir / "frame_99999.png"));
  std::size_t count = 0;
  for (const auto& e : std::filesystem::directory_iterator(s.dir))
    count += e.path().extension() == ".png";
  EXPECT_EQ(count, r.frames);
  EXPECT_EQ(r.files.front().filename(), "frame_00000.png");
  const RgbImage first = read_png(r.files.front()), last = read_png(r.files.back());
  EXPECT_EQ(first.width, 160);
  EXPECT_EQ(first.height, 120);
  EXPECT_NE(first.pixels, last.pixels);
  EXPECT_GT(r.render_seconds, 0);
  EXPECT_GT(r.encode_seconds, 0);
}

// A set interrupt flag stops the sequence before its first frame: no frames, no video, no
// temporary files, and the result says so (cmg render then exits 130).
TEST(RenderSequence, InterruptStopsBeforeTheNextFrame) {
  const auto dir = test::scratch_dir("render_interrupt");
  RenderConfig c;
  c.width = 160;
  c.height = 120;
  SequenceConfig s;
  s.dir = dir / "frames";
  s.step = 0.05;
  if (find_ffmpeg()) s.video = dir / "motion.mp4";
  const std::atomic<bool> stop{true};
  const SequenceResult r =
      render_sequence(test::render_problem(), test::render_path(), c, s, &stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.frames, 0u);
  EXPECT_GT(r.planned_frames, 10u);
  EXPECT_TRUE(r.files.empty());
  EXPECT_FALSE(r.video_written);
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    EXPECT_TRUE(e.is_directory()) << e.path();  // nothing written
}

TEST(RenderSequence, VideoThroughFfmpegWhenInstalled) {
  if (!find_ffmpeg()) GTEST_SKIP() << "ffmpeg not installed";
  const auto dir = test::scratch_dir("render_video");
  RenderConfig c;
  c.width = 161;  // odd sizes are padded for yuv420p
  c.height = 121;
  SequenceConfig s;
  s.video = dir / "out" / "motion.mp4";
  s.step = 0.05;
  const SequenceResult r = render_sequence(test::render_problem(), test::render_path(), c, s);
  EXPECT_TRUE(r.video_written) << r.video_message;
  ASSERT_TRUE(std::filesystem::exists(s.video));
  EXPECT_GT(std::filesystem::file_size(s.video), 1000u);
  for (const auto& e : std::filesystem::directory_iterator(dir / "out"))
    EXPECT_EQ(e.path().filename(), "motion.mp4");  // no temporary left behind
}

TEST(RenderText, GlyphsAndSizes) {
  RgbImage img(20, 10, {0, 0, 0});
  draw_text(img, 1, 1, "8", {255, 255, 255});
  int lit = 0;
  for (std::size_t i = 0; i < img.pixels.size(); i += 3) lit += img.pixels[i] == 255;
  EXPECT_EQ(lit, 17);               // 3+2+2+3+2+2+3 cells
  EXPECT_EQ(img.at(2, 1)[0], 255);  // top bar starts one cell in
  EXPECT_EQ(img.at(1, 1)[0], 0);
  EXPECT_EQ(text_size("ab", 2)[0], 22);
  EXPECT_EQ(text_size("a\nb", 1)[1], 16);
}

TEST(RenderConfigParse, SizesAndColours) {
  EXPECT_EQ(parse_size("1280x720"), (std::array<int, 2>{1280, 720}));
  EXPECT_THROW(parse_size("1280*720"), InputError);
  EXPECT_NEAR(parse_colour("#ff8000")[1], 128 / 255.0, 1e-6);
  EXPECT_NEAR(parse_colour("0.2,0.4,1")[2], 1.0, 1e-6);
  EXPECT_THROW(parse_colour("red"), InputError);
  EXPECT_THROW(parse_colour("2,0,0"), InputError);
  RenderConfig c;
  c.width = 10;
  EXPECT_THROW(validate(c), InputError);
  // Finite but absurd camera values put a NaN or a broken far plane into the MuJoCo scene.
  c = RenderConfig{};
  EXPECT_NO_THROW(validate(c));
  c.azimuth = 1e308;
  EXPECT_THROW(validate(c), InputError);
  c = RenderConfig{};
  c.distance = 1e308;
  EXPECT_THROW(validate(c), InputError);
}

}  // namespace
}  // namespace cmg
