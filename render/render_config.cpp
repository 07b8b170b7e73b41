#include "render/render_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>

#include "models/error.h"

namespace cmg {

namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double degrees) {
  return degrees * kPi / 180.0;
}

void check(bool ok, const std::string& what) {
  if (!ok) throw InputError("render: " + what);
}

}  // namespace

void validate(const RenderConfig& c) {
  check(c.width >= 16 && c.width <= 8192 && c.height >= 16 && c.height <= 8192,
        "frame size must be 16..8192 pixels a side, got " + std::to_string(c.width) + "x" +
            std::to_string(c.height));
  // 1e308 degrees put a NaN into the MuJoCo scene, and a 1e308 distance broke its far plane.
  check(std::abs(c.azimuth) <= 3600.0, "azimuth must be in [-3600, 3600] degrees");
  check(std::isfinite(c.elevation) && std::abs(c.elevation) < 90.0,
        "elevation must be in (-90, 90) degrees, got " + std::to_string(c.elevation));
  check(c.distance >= 0.0 && c.distance <= 1000.0,
        "distance must be in [0, 1000] (normalized; 0 = fit)");
  check(c.fovy > 1.0 && c.fovy < 150.0, "fovy must be in (1, 150) degrees");
  check(c.margin >= 0.2 && c.margin <= 10.0, "margin must be in [0.2, 10]");
  check(c.msaa >= 0 && c.msaa <= 16, "msaa must be 0..16, got " + std::to_string(c.msaa));
  check(c.shadow_size >= 64 && c.shadow_size <= 8192, "shadow size must be 64..8192");
  check(c.panels >= 1 && c.panels <= 64, "panels must be 1..64, got " + std::to_string(c.panels));
  check(c.columns >= 0 && c.columns <= 64, "columns must be 0..64");
  check(c.tight_gap >= 0.0 && c.tight_gap < 1.0, "tight gap must be in [0, 1)");
  check(c.strip_step > 0.0 && c.strip_step < 1.0, "strip step must be in (0, 1)");
  check(c.png_level >= 0 && c.png_level <= 9, "PNG level must be 0..9");
  check(c.encode_threads >= 0 && c.encode_threads <= 256, "encode threads must be 0..256");
  for (float v : c.static_rgba) check(v >= 0.0f && v <= 1.0f, "colour values must be in [0, 1]");
  for (float v : c.moving_rgba) check(v >= 0.0f && v <= 1.0f, "colour values must be in [0, 1]");
  check(c.static_rgba[3] > 0.0f && c.moving_rgba[3] > 0.0f, "part alpha must be > 0");
}

std::array<int, 2> parse_size(const std::string& text) {
  static const std::regex re(R"(\s*(\d{1,5})\s*[xX]\s*(\d{1,5})\s*)");
  std::smatch m;
  if (!std::regex_match(text, m, re))
    throw InputError("size '" + text + "' is not WIDTHxHEIGHT, e.g. 1280x720");
  return {std::stoi(m[1]), std::stoi(m[2])};
}

std::array<float, 3> parse_colour(const std::string& text) {
  static const std::regex hex(R"(#?([0-9a-fA-F]{2})([0-9a-fA-F]{2})([0-9a-fA-F]{2}))");
  static const std::regex floats(R"(\s*([0-9.]+)\s*,\s*([0-9.]+)\s*,\s*([0-9.]+)\s*)");
  std::smatch m;
  std::array<float, 3> out{};
  if (std::regex_match(text, m, hex)) {
    for (int i = 0; i < 3; ++i) out[i] = std::stoi(m[i + 1].str(), nullptr, 16) / 255.0f;
    return out;
  }
  if (std::regex_match(text, m, floats)) {
    for (int i = 0; i < 3; ++i) out[i] = std::stof(m[i + 1].str());
    if (std::all_of(out.begin(), out.end(), [](float v) { return v >= 0.0f && v <= 1.0f; }))
      return out;
  }
  throw InputError("colour '" + text + "' is not #rrggbb or r,g,b with values in [0, 1]");
}

Eigen::Vector3d RenderCamera::forward() const {
  const double a = rad(azimuth), e = rad(elevation);
  return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

Eigen::Vector3d RenderCamera::up() const {
  const double a = rad(azimuth), e = rad(elevation);
  return {-std::sin(e) * std::cos(a), -std::sin(e) * std::sin(a), std::cos(e)};
}

Eigen::Vector2d RenderCamera::project(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d v = point - eye();
  const double z = v.dot(forward());
  const double t = std::tan(rad(fovy) / 2.0);
  const double aspect = static_cast<double>(width) / height;
  const double nx = v.dot(right()) / z / (t * aspect);
  const double ny = v.dot(up()) / z / t;
  return {(nx + 1.0) / 2.0 * width, (1.0 - ny) / 2.0 * height};
}

RenderCamera frame_camera(const Eigen::Vector3d& center, double radius, const RenderConfig& c) {
  RenderCamera cam;
  cam.lookat = center;
  cam.radius = radius;
  cam.azimuth = c.azimuth;
  cam.elevation = c.elevation;
  cam.fovy = c.fovy;
  cam.width = c.width;
  cam.height = c.height;
  if (c.distance > 0.0) {
    cam.distance = c.distance;
  } else {
    // The sphere fits when its tangent cone's half angle is within the narrower half field.
    const double half_v = rad(c.fovy) / 2.0;
    const double half_h = std::atan(std::tan(half_v) * c.width / c.height);
    cam.distance = c.margin * radius / std::sin(std::min(half_v, half_h));
  }
  return cam;
}

}  // namespace cmg
