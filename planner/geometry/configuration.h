#pragma once
// The planner's chart of SE(3): q = (x, y, z, roll, pitch, yaw) with
// R = Rz(yaw) * Ry(pitch) * Rx(roll), roll and yaw in [-pi, pi), pitch in [-pi/2, pi/2]
// (the CMG-RRT paper, section 2.1). Conversions to poses happen only here.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "models/pose.h"

namespace cmg {

using Config = Eigen::Matrix<double, 6, 1>;
using ConstraintRow = Eigen::Matrix<double, 6, 1>;

/// Rotation matrix of the chart's roll, pitch, yaw.
Eigen::Matrix3d rpy_to_rotation(double roll, double pitch, double yaw);

/// Chart angles of a rotation (pitch in [-pi/2, pi/2]; at gimbal lock roll is set to 0).
Eigen::Vector3d rotation_to_rpy(const Eigen::Matrix3d& rotation);

/// Partial derivatives dR/droll, dR/dpitch, dR/dyaw at the given angles.
std::array<Eigen::Matrix3d, 3> rpy_rotation_derivatives(double roll, double pitch, double yaw);

Eigen::Isometry3d config_to_isometry(const Config& q);
Config isometry_to_config(const Eigen::Isometry3d& t);
inline Pose config_to_pose(const Config& q) { return Pose::from_isometry(config_to_isometry(q)); }
inline Config pose_to_config(const Pose& p) { return isometry_to_config(p.isometry()); }

/// Wraps an angle into [-pi, pi).
double wrap_angle(double a);

}  // namespace cmg
