#pragma once
// What a rendered frame looks like: size, camera, colours, lights, quality, and the strip's
// panel layout. All lengths are in normalized units (the problem's unit sphere).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace cmg {

enum class Framing {
  path,      ///< bounding sphere of the static part and the moving part at every pose of the path
  assembly,  ///< bounding sphere of the assembled pair (static part + moving part at start)
};

enum class CameraMode {
  follow,  ///< strip: each panel framed on the parts at its pose; sequence: a camera following them
  fixed,   ///< one camera for every panel and frame, fitted as RenderConfig::framing says
};

struct RenderConfig {
  int width = 640;  ///< frame (panel) size in pixels
  int height = 480;
  double azimuth = 135.0;    ///< degrees about +z, MuJoCo convention
  double elevation = -25.0;  ///< degrees; negative looks down
  double distance = 0.0;     ///< camera distance from the sphere centre; 0 = fit the sphere
  double fovy = 35.0;        ///< vertical field of view, degrees
  double margin = 1.08;      ///< fitted size times this: > 1 leaves room, < 1 zooms in (crops)
  CameraMode camera = CameraMode::follow;
  Framing framing = Framing::path;  ///< what the fixed camera frames
  std::array<float, 4> static_rgba{0.55f, 0.63f, 0.75f, 1.0f};
  std::array<float, 4> moving_rgba{0.95f, 0.50f, 0.12f, 1.0f};
  std::array<float, 3> background_top{0.98f, 0.98f, 0.99f};
  std::array<float, 3> background_bottom{0.80f, 0.82f, 0.86f};
  bool shadows = true;
  int msaa = 4;                ///< multisamples, 0 = no anti-aliasing
  int shadow_size = 2048;      ///< shadow map texture size
  bool show_contacts = false;  ///< mark the oracle's contact samples with small red dots
  double crease_degrees = 35;  ///< sharper edges are shaded flat, smoother ones smooth
  bool labels = true;          ///< panel labels on strips, an s= caption on sequence frames
  // Strip layout
  int panels = 6;
  int columns = 0;           ///< 0 = all panels in one row
  double tight_gap = 0.0;    ///< poses closer than this (normalized) count as tight; 0 = 3 delta
  double strip_step = 0.01;  ///< strip samples the path at this step (normalized units)
  // Output
  int png_level = 1;       ///< zlib level of written PNGs
  int encode_threads = 0;  ///< PNG encoders for sequences; 0 = all cores
};

/// Throws InputError naming the field when a value is out of range.
void validate(const RenderConfig& config);

/// "WxH" -> {W, H}; throws InputError.
std::array<int, 2> parse_size(const std::string& text);
/// "#rrggbb", "rrggbb" or "r,g,b" (0-1 floats) -> RGB in [0, 1]; throws InputError.
std::array<float, 3> parse_colour(const std::string& text);

/// A fixed perspective camera (MuJoCo's free camera: looks at `lookat` from `distance` along
/// azimuth/elevation, up is +z as far as possible).
struct RenderCamera {
  Eigen::Vector3d lookat = Eigen::Vector3d::Zero();
  double radius = 1.0;  ///< the framed sphere (centre = lookat); sizes lights and clipping
  double distance = 3.0;
  double azimuth = 135.0;
  double elevation = -25.0;
  double fovy = 35.0;
  int width = 640;
  int height = 480;

  Eigen::Vector3d forward() const;
  Eigen::Vector3d up() const;
  Eigen::Vector3d right() const { return forward().cross(up()); }
  Eigen::Vector3d eye() const { return lookat - distance * forward(); }
  /// Pixel coordinates (x right, y down, pixel centres at +0.5) of a world point in front of
  /// the camera.
  Eigen::Vector2d project(const Eigen::Vector3d& point) const;
};

/// Camera looking at the sphere's centre from the configured angles, at the configured distance
/// or at the distance where the whole sphere fits in both directions.
RenderCamera frame_camera(const Eigen::Vector3d& center, double radius, const RenderConfig& config);

}  // namespace cmg
