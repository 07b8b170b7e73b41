#pragma once
// The configuration-space metric d_C of the CMG-RRT paper (section 2.2): Euclidean on the
// translation, great-circle on each chart angle, combined by root-sum-square; straight lines in
// the chart with wrapped angles; a displacement bound for certified edges.
#include <random>

#include "planner/geometry/configuration.h"

namespace cmg {

/// b - a with each angle difference wrapped into [-pi, pi) (pitch is not periodic but its range
/// is within pi, so wrapping never changes it).
Config chart_difference(const Config& a, const Config& b);

/// d_C(a, b).
double config_distance(const Config& a, const Config& b);

/// a + t (b - a) along the wrapped difference, angles wrapped back into range.
Config interpolate(const Config& a, const Config& b, double t);

/// Brings roll/yaw into [-pi, pi) and pitch into [-pi/2, pi/2] (reflecting through the pole
/// keeps the same rotation).
Config canonical(const Config& q);

/// Upper bound of the rotation angle swept along a chart segment with angle changes (droll,
/// dpitch, dyaw), i.e. of the integral of |omega|. For R = Rz(yaw) Ry(pitch) Rx(roll),
/// |omega|^2 = roll'^2 + pitch'^2 + yaw'^2 - 2 roll' yaw' sin(pitch) (the pitch axis is
/// orthogonal to the other two), so |omega| <= sqrt((|roll'| + |yaw'|)^2 + pitch'^2), attained
/// at pitch = -+90 deg; up to sqrt(2) below the sum of the three angles.
double rotation_travel_bound(double droll, double dpitch, double dyaw);

/// Upper bound of how far any point within `radius` of the moving frame's origin moves along the
/// chart segment a -> b: |dt| + radius * rotation_travel_bound(droll, dpitch, dyaw).
double displacement_bound(const Config& a, const Config& b, double radius);

/// Axis-aligned sampling bounds of the chart.
struct ChartBounds {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(-1.0);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(1.0);
};

/// Uniform translation in the bounds and Haar-uniform rotation (not uniform in the angles).
Config random_config(std::mt19937_64& rng, const ChartBounds& bounds);

/// A uniform random rotation (Shoemake's method).
Eigen::Matrix3d random_rotation(std::mt19937_64& rng);

/// Re-expresses q in a world frame rotated by `frame`: T' = frame * T(q).
Config rotate_config(const Eigen::Matrix3d& frame, const Config& q);

/// Uniform double in [0, 1) from 53 random bits (identical across standard libraries).
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

}  // namespace cmg
