#pragma once
// Cameras fitted to the parts. The view direction is fixed (RenderConfig azimuth and elevation,
// the same for every panel and frame, so a strip reads as one motion); the eye is placed as close
// as it can be while every point of a set projects inside the frame with the configured margin.
// Bounds of point sets merge (the union's bounds), so framing the parts over a window of poses
// costs a few comparisons a pose.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <vector>

#include "models/mesh.h"
#include "models/pose.h"
#include "render/render_config.h"

namespace cmg {

/// A point set as the fit sees it. In the camera basis (x right, y up, z forward) a point
/// (x, y, z) is in the frame of an eye at (ex, ey, ez) when -left <= (x - ex) / (z - ez) <= right
/// and -down <= (y - ey) / (z - ez) <= up, the four being the tangents of the frame's usable part
/// (shrunk by the margin); so the set is in frame when
/// x_low + ez right <= ex <= x_high - ez left (and the same for y).
struct ViewBounds {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_low = -kInf;     ///< max of x - z right
  double x_high = kInf;     ///< min of x + z left
  double y_low = -kInf;     ///< max of y - z up
  double y_high = kInf;     ///< min of y + z down
  double nearest = kInf;    ///< min of z
  Eigen::AlignedBox3d box;  ///< the points' box in world coordinates (look-at depth, lights)

  bool empty() const { return box.isEmpty(); }
  /// Bounds of the union of both sets.
  void merge(const ViewBounds& other);
};

class CameraFit {
 public:
  /// View direction, field of view, margin, frame size and distance from `config`; the parts
  /// are kept out of `top_pixels` rows at the top and `bottom_pixels` at the bottom (labels).
  explicit CameraFit(const RenderConfig& config, int top_pixels = 0, int bottom_pixels = 0);

  /// Bounds of `pose * v` over the vertices.
  ViewBounds bounds(const std::vector<Eigen::Vector3d>& vertices,
                    const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) const;
  /// The closest eye (world coordinates) from which the whole set is in frame, centred on it.
  Eigen::Vector3d eye(const ViewBounds& set) const;
  /// The camera at `eye` (a configured distance > 0 moves it to that distance in front of the
  /// set's box centre), looking at the point of its axis at the depth of the box centre; its
  /// radius is that of the sphere about the look-at point holding the box.
  RenderCamera camera(const Eigen::Vector3d& eye, const ViewBounds& set) const;
  RenderCamera camera(const ViewBounds& set) const { return camera(eye(set), set); }

 private:
  RenderCamera view_;  ///< orientation, field of view and size of every fitted camera
  double distance_ = 0, right_ = 0, left_ = 0, up_ = 0, down_ = 0;  ///< tangents
};

/// How much of a frame the parts take: the box of their projected vertices (the box of the
/// pixels MuJoCo draws for them, tests/test_render_framing.cpp), clipped to the frame.
struct FrameFill {
  double span = 0;  ///< the box's larger side over the frame's (in width or in height)
  double area = 0;  ///< the box's area over the frame's
};

/// The fill of the static part and the moving part at `pose` seen through `camera`.
FrameFill parts_fill(const RenderCamera& camera, const Mesh& static_part, const Mesh& moving_part,
                     const Pose& pose);

/// Cameras for a sequence that follow the parts: frame k frames the union of the static part
/// (`fixed_part`) and the moving part at the poses k - window .. k + window, and its eye is a
/// triangle-weighted mean of those frames' eyes. Every frame's parts stay in frame (the eyes that
/// frame a set form a convex set, and every eye averaged for frame k frames pose k); a window's
/// bounds change by at most the parts' largest step between frames, so the camera moves
/// smoothly and at most a few times as far as the parts do. window 0 fits every frame alone.
std::vector<RenderCamera> follow_cameras(const CameraFit& fit, const ViewBounds& fixed_part,
                                         const Mesh& moving_part, const std::vector<Pose>& poses,
                                         int window);

}  // namespace cmg
