#include "tests/test_render_fixture.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "models/atomic_file.h"
#include "models/problem.h"

namespace cmg::test {

namespace {
const char* scene() {
  return CMG_SOURCE_DIR "/scenes/peg_in_hole.json";
}

SetupConfig small_setup() {
  SetupConfig c;
  c.sdf.resolution = 64;
  c.samples = 2000;
  return c;
}
// Hue (degrees), saturation and value of a pixel.
std::array<double, 3> hsv(const std::uint8_t* p) {
  const double r = p[0] / 255.0, g = p[1] / 255.0, b = p[2] / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b}), d = mx - mn;
  double h = 0;
  if (d > 0) {
    if (mx == r)
      h = 60 * std::fmod((g - b) / d + 6, 6);
    else if (mx == g)
      h = 60 * ((b - r) / d + 2);
    else
      h = 60 * ((r - g) / d + 4);
  }
  return {h, mx > 0 ? d / mx : 0, mx};
}

}  // namespace

const PreparedProblem& render_problem() {
  static const PreparedProblem p = prepare_problem(load_problem(scene()), small_setup());
  return p;
}

Path render_path() {
  const Problem& pr = render_problem().problem;
  Path path;
  path.poses.push_back(pr.start);
  Pose out = pr.start;
  out.position.z() = 1.9;  // the peg's bottom is 0.1 above the block
  path.poses.push_back(out);
  Pose aside;
  aside.position = {1.2, 0.8, 2.4};
  aside.orientation = Eigen::AngleAxisd(0.5236, Eigen::Vector3d::UnitX());
  path.poses.push_back(aside);
  path.poses.push_back(pr.goal);
  return path;
}

std::filesystem::path write_render_path(const std::filesystem::path& dir) {
  const auto file = dir / "peg.path";
  write_path(render_path(), file);
  const auto& n = render_problem().normalized.normalization;
  nlohmann::json sidecar = {
      {"format", "cmg-path-1"},
      {"problem_file", std::filesystem::absolute(scene()).string()},
      {"path_file", std::filesystem::absolute(file).string()},
      {"planner", "hand-made"},
      {"seed", 0},
      {"solved", true},
      {"setup", to_json(small_setup())},
      {"normalization",
       {{"scale", n.scale},
        {"center", {n.center.x(), n.center.y(), n.center.z()}},
        {"moving_offset", {n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z()}}}}};
  write_file_atomic(sidecar_file(file), sidecar.dump(2));
  return file;
}

// Hue within 15 degrees, saturation at least half the reference's, not black.
bool has_colour(const std::uint8_t* p, const std::array<float, 4>& rgba) {
  const std::uint8_t ref[3] = {static_cast<std::uint8_t>(rgba[0] * 255),
                               static_cast<std::uint8_t>(rgba[1] * 255),
                               static_cast<std::uint8_t>(rgba[2] * 255)};
  const auto a = hsv(p), b = hsv(ref);
  const double dh = std::min(std::abs(a[0] - b[0]), 360 - std::abs(a[0] - b[0]));
  return dh < 15 && a[1] > 0.5 * b[1] && a[2] > 0.15;
}

Blob find_colour(const RgbImage& img, int x0, int y0, int w, int h,
                 const std::array<float, 4>& rgba) {
  Blob b;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x)
      if (has_colour(img.at(x, y), rgba)) {
        ++b.count;
        b.centroid += Eigen::Vector2d(x - x0 + 0.5, y - y0 + 0.5);
        b.box.extend(Eigen::Vector2d(x - x0, y - y0));
        b.box.extend(Eigen::Vector2d(x - x0 + 1, y - y0 + 1));
      }
  if (b.count) b.centroid /= static_cast<double>(b.count);
  return b;
}

Eigen::AlignedBox2d parts_box(const RgbImage& img, int x0, int y0, int w, int h,
                              const std::array<std::uint8_t, 3>& background, int tolerance) {
  Eigen::AlignedBox2d box;
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) {
      const std::uint8_t* p = img.at(x, y);
      for (int i = 0; i < 3; ++i)
        if (std::abs(p[i] - background[i]) > tolerance) {
          box.extend(Eigen::Vector2d(x - x0, y - y0));
          box.extend(Eigen::Vector2d(x - x0 + 1, y - y0 + 1));
          break;
        }
    }
  return box;
}

}  // namespace cmg::test
