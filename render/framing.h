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
/// (x, y, z) is in the frame of an eye at (ex, ey, ez) when |x - ex| <= (z - ez) tx and
/// |y - ey| <= (z - ez) ty, tx and ty being the half fields' tangents over the margin; so the
/// set is in frame when x_low + ez tx <= ex <= x_high - ez tx (and the same for y).
struct ViewBounds {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double x_low = -kInf;   ///< max of x - z tx
  double x_high = kInf;   ///< min of x + z tx
  double y_low = -kInf;   ///< max of y - z ty
  double y_high = kInf;   ///< min of y + z ty
  double nearest = kInf;  ///< min of z
  Eigen::AlignedBox3d box;  ///< the points' box in world coordinates (look-at depth, lights)

  bool empty() const { return box.isEmpty(); }
  /// Bounds of the union of both sets.
  void merge(const ViewBounds& other);
};

class CameraFit {
 public:
  /// View direction, field of view, margin, frame size and distance from `config`.
  explicit CameraFit(const RenderConfig& config);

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
  double distance_ = 0, tx_ = 0, ty_ = 0;
};

/// Cameras for a sequence that follow the parts: frame k frames the union of the static part
/// (`fixed_part`) and the moving part at the poses k - window .. k + window, and its eye is a
/// triangle-weighted mean of those frames' eyes. Every frame's parts stay in frame (the eyes that
/// frame a set form a convex set, and every eye averaged for frame k frames pose k), and the
/// camera moves at most as fast as the parts. window 0 fits every frame alone.
std::vector<RenderCamera> follow_cameras(const CameraFit& fit, const ViewBounds& fixed_part,
                                         const Mesh& moving_part, const std::vector<Pose>& poses,
                                         int window);

}  // namespace cmg
