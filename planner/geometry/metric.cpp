#include "planner/geometry/metric.h"

#include <cmath>

namespace cmg {

Config chart_difference(const Config& a, const Config& b) {
  Config d = b - a;
  for (int i = 3; i < 6; ++i) d[i] = wrap_angle(d[i]);
  return d;
}

double config_distance(const Config& a, const Config& b) {
  return chart_difference(a, b).norm();
}

Config interpolate(const Config& a, const Config& b, double t) {
  Config q = a + t * chart_difference(a, b);
  q[3] = wrap_angle(q[3]);
  q[5] = wrap_angle(q[5]);
  return q;
}

Config canonical(const Config& q) {
  Config c = q;
  double pitch = wrap_angle(c[4]);
  double roll = c[3], yaw = c[5];
  if (pitch > M_PI / 2 || pitch < -M_PI / 2) {
    // (r, p, y) and (r + pi, pi - p, y + pi) are the same rotation.
    pitch = (pitch > 0 ? M_PI : -M_PI) - pitch;
    roll += M_PI;
    yaw += M_PI;
  }
  c[3] = wrap_angle(roll);
  c[4] = pitch;
  c[5] = wrap_angle(yaw);
  return c;
}

double rotation_travel_bound(double droll, double dpitch, double dyaw) {
  return std::hypot(std::abs(droll) + std::abs(dyaw), dpitch);
}

double displacement_bound(const Config& a, const Config& b, double radius) {
  const Config d = chart_difference(a, b);
  return d.head<3>().norm() + radius * rotation_travel_bound(d[3], d[4], d[5]);
}

Eigen::Matrix3d random_rotation(std::mt19937_64& rng) {
  const double u1 = uniform01(rng), u2 = uniform01(rng), u3 = uniform01(rng);
  const double a = std::sqrt(1 - u1), b = std::sqrt(u1);
  const Eigen::Quaterniond q(b * std::cos(2 * M_PI * u3), a * std::sin(2 * M_PI * u2),
                             a * std::cos(2 * M_PI * u2), b * std::sin(2 * M_PI * u3));
  return q.normalized().toRotationMatrix();
}

Config random_config(std::mt19937_64& rng, const ChartBounds& bounds) {
  Config q;
  for (int i = 0; i < 3; ++i) q[i] = bounds.lo[i] + uniform01(rng) * (bounds.hi[i] - bounds.lo[i]);
  q.tail<3>() = rotation_to_rpy(random_rotation(rng));
  return q;
}

Config rotate_config(const Eigen::Matrix3d& frame, const Config& q) {
  Eigen::Isometry3d t = config_to_isometry(q);
  t.linear() = frame * t.linear();
  t.translation() = frame * t.translation();
  return isometry_to_config(t);
}

}  // namespace cmg
