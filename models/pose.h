#pragma once
// Rigid pose value type: p_world = orientation * p_local + position.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace cmg {

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation.toRotationMatrix();
    t.translation() = position;
    return t;
  }
  static Pose from_isometry(const Eigen::Isometry3d& t) {
    Pose p;
    p.position = t.translation();
    p.orientation = Eigen::Quaterniond(t.rotation()).normalized();
    return p;
  }
  static Pose from_wxyz(const Eigen::Vector3d& position, double w, double x, double y, double z) {
    Pose p;
    p.position = position;
    p.orientation = Eigen::Quaterniond(w, x, y, z);
    return p;
  }
};

/// The pose a fraction t of the way from a to b: position linear, orientation by slerp. Every
/// consumer of a path interpolates its poses this way (densify, re-validation, replay).
inline Pose interpolate(const Pose& a, const Pose& b, double t) {
  Pose p;
  p.position = a.position + t * (b.position - a.position);
  p.orientation = a.orientation.slerp(t, b.orientation);
  return p;
}

}  // namespace cmg
