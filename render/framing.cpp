#include "render/framing.h"

#include <algorithm>
#include <cmath>

namespace cmg {

void ViewBounds::merge(const ViewBounds& o) {
  x_low = std::max(x_low, o.x_low);
  x_high = std::min(x_high, o.x_high);
  y_low = std::max(y_low, o.y_low);
  y_high = std::min(y_high, o.y_high);
  nearest = std::min(nearest, o.nearest);
  box.extend(o.box);
}

CameraFit::CameraFit(const RenderConfig& config, int top_pixels, int bottom_pixels)
    : view_(frame_camera(Eigen::Vector3d::Zero(), 1.0, config)), distance_(config.distance) {
  const double tan_v = std::tan(config.fovy * M_PI / 360.0);
  right_ = left_ = tan_v * config.width / config.height / config.margin;
  // The usable rows in normalized device units (+1 = top), shrunk about their middle.
  const int keep_out = std::clamp(top_pixels + bottom_pixels, 0, config.height / 2);
  const int top = std::min(std::max(0, top_pixels), keep_out);
  const double high = 1.0 - 2.0 * top / config.height;
  const double low = -1.0 + 2.0 * (keep_out - top) / config.height;
  const double middle = 0.5 * (high + low), half = 0.5 * (high - low) / config.margin;
  up_ = tan_v * (middle + half);
  down_ = tan_v * (half - middle);
}

ViewBounds CameraFit::bounds(const std::vector<Eigen::Vector3d>& vertices,
                             const Eigen::Isometry3d& pose) const {
  const Eigen::Vector3d right = view_.right(), up = view_.up(), forward = view_.forward();
  ViewBounds b;
  for (const Eigen::Vector3d& v : vertices) {
    const Eigen::Vector3d p = pose * v;
    const double x = p.dot(right), y = p.dot(up), z = p.dot(forward);
    b.x_low = std::max(b.x_low, x - z * right_);
    b.x_high = std::min(b.x_high, x + z * left_);
    b.y_low = std::max(b.y_low, y - z * up_);
    b.y_high = std::min(b.y_high, y + z * down_);
    b.nearest = std::min(b.nearest, z);
    b.box.extend(p);
  }
  return b;
}

Eigen::Vector3d CameraFit::eye(const ViewBounds& s) const {
  if (s.empty()) return view_.eye();
  // The feasible interval of ex at depth ez is [x_low + ez right, x_high - ez left]: the
  // closest eye is where the first of the two intervals closes; each coordinate is its
  // interval's midpoint (the other set is centred in its direction).
  double ez =
      std::min((s.x_high - s.x_low) / (right_ + left_), (s.y_high - s.y_low) / (up_ + down_));
  // Keep the eye out of the parts (a set seen end-on could bring it up to its nearest point).
  const double near_gap = 0.05 * 0.5 * s.box.diagonal().norm() + 1e-6;
  ez = std::min(ez, s.nearest - near_gap);
  const double ex = 0.5 * (s.x_low + ez * right_ + s.x_high - ez * left_);
  const double ey = 0.5 * (s.y_low + ez * up_ + s.y_high - ez * down_);
  return ex * view_.right() + ey * view_.up() + ez * view_.forward();
}

RenderCamera CameraFit::camera(const Eigen::Vector3d& eye, const ViewBounds& s) const {
  RenderCamera cam = view_;
  const Eigen::Vector3d forward = view_.forward();
  const Eigen::Vector3d centre =
      s.empty() ? Eigen::Vector3d(Eigen::Vector3d::Zero()) : Eigen::Vector3d(s.box.center());
  Eigen::Vector3d from = eye;
  if (distance_ > 0) from += ((centre - eye).dot(forward) - distance_) * forward;
  cam.distance = std::max(1e-6, (centre - from).dot(forward));
  cam.lookat = from + cam.distance * forward;
  cam.radius = 1e-6;
  if (!s.empty())
    for (int i = 0; i < 8; ++i)
      cam.radius = std::max(
          cam.radius,
          (s.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)) - cam.lookat).norm());
  return cam;
}

FrameFill parts_fill(const RenderCamera& camera, const Mesh& static_part, const Mesh& moving_part,
                     const Pose& pose) {
  Eigen::AlignedBox2d box;
  const Eigen::Vector3d eye = camera.eye(), forward = camera.forward();
  auto add = [&](const Eigen::Vector3d& p) {
    if ((p - eye).dot(forward) > 0) box.extend(camera.project(p));
  };
  for (const auto& v : static_part.vertices) add(v);
  const Eigen::Isometry3d moved = pose.isometry();
  for (const auto& v : moving_part.vertices) add(moved * v);
  const Eigen::AlignedBox2d frame(Eigen::Vector2d::Zero(),
                                  Eigen::Vector2d(camera.width, camera.height));
  box = box.intersection(frame);
  FrameFill fill;
  if (box.isEmpty()) return fill;
  const Eigen::Vector2d size = box.sizes().cwiseQuotient(frame.sizes());
  fill.span = size.maxCoeff();
  fill.area = size.prod();
  return fill;
}

std::vector<RenderCamera> follow_cameras(const CameraFit& fit, const ViewBounds& fixed_part,
                                         const Mesh& moving_part, const std::vector<Pose>& poses,
                                         int window) {
  const int n = static_cast<int>(poses.size());
  const int w = std::max(0, window);
  std::vector<ViewBounds> at(poses.size());
  for (int k = 0; k < n; ++k) {
    at[k] = fixed_part;
    at[k].merge(fit.bounds(moving_part.vertices, poses[k].isometry()));
  }
  std::vector<ViewBounds> seen(poses.size());  // the union framed by frame k
  std::vector<Eigen::Vector3d> eyes(poses.size());
  for (int k = 0; k < n; ++k) {
    for (int j = std::max(0, k - w); j <= std::min(n - 1, k + w); ++j) seen[k].merge(at[j]);
    eyes[k] = fit.eye(seen[k]);
  }
  std::vector<RenderCamera> out;
  out.reserve(poses.size());
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double weights = 0;
    for (int j = std::max(0, k - w); j <= std::min(n - 1, k + w); ++j) {
      const double weight = w + 1 - std::abs(j - k);
      sum += weight * eyes[j];
      weights += weight;
    }
    out.push_back(fit.camera(sum / weights, seen[k]));
  }
  return out;
}

}  // namespace cmg
