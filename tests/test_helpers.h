#pragma once
// Small meshes and utilities shared by the tests.
#include <filesystem>
#include <random>
#include <string>

#include "models/mesh.h"

namespace cmg::test {

/// Axis-aligned box [lo, hi], 12 outward triangles.
Mesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
/// UV sphere of radius r about c.
Mesh sphere_mesh(const Eigen::Vector3d& c, double r, int slices = 24, int stacks = 12);
/// One mesh holding both meshes' triangles (b's indices shifted), e.g. two walls of a slot.
Mesh merged_mesh(const Mesh& a, const Mesh& b);
/// Torus about the z axis: major radius R, minor radius r.
Mesh torus_mesh(double R, double r, int major = 32, int minor = 16);

/// A fresh empty folder under the build tree for one test.
std::filesystem::path scratch_dir(const std::string& name);

/// Signed distance by brute force: unsigned distance to every triangle, sign by winding number.
double brute_signed_distance(const Mesh& mesh, const Eigen::Vector3d& p);

}  // namespace cmg::test
