#pragma once
// Exact point and ray queries on a triangle mesh through an AABB tree: signed distance (sign from
// angle-weighted pseudonormals, exact for closed manifold meshes), ray casts and box queries.
// Used to measure how far convex pieces stray from the true surface; independent of the SDF grid.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "models/mesh.h"
#include "sim/box_tree.h"

namespace cmg::sim {

class MeshQuery {
 public:
  MeshQuery() = default;
  explicit MeshQuery(const Mesh& mesh);

  /// Signed distance to the surface: positive outside, negative inside.
  double signed_distance(const Eigen::Vector3d& p) const;
  /// Unsigned distance and the closest surface point.
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest = nullptr) const;
  /// First hit of the ray origin + t dir (dir unit length) with t in (0, t_max]; t_max if none.
  double raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  /// Appends the triangles whose bounding box overlaps `box`.
  void triangles_in_box(const Eigen::AlignedBox3d& box, std::vector<int>& out) const;

  const Mesh& mesh() const { return mesh_; }
  const Eigen::Vector3d& face_normal(int t) const { return face_normal_[t]; }
  /// Angle-weighted vertex normal (unit, outward).
  const Eigen::Vector3d& vertex_normal(int v) const { return vertex_normal_[v]; }

 private:
  struct Closest {
    double d2;
    Eigen::Vector3d point;
    int triangle;
    int feature;  ///< 0-2 vertex, 3-5 edge (ab, bc, ca), 6 face (classified in signed_distance)
  };
  Closest closest(const Eigen::Vector3d& p) const;

  Mesh mesh_;
  BoxTree tree_;  ///< over the triangles
  std::vector<Eigen::Vector3d> face_normal_;
  std::vector<Eigen::Vector3d> vertex_normal_;
  std::vector<Eigen::Vector3d> edge_normal_;  ///< 3 per triangle: ab, bc, ca pseudonormals
};

}  // namespace cmg::sim
