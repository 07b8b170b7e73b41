#pragma once
// A convex polytope as vertices + outward triangles + face planes, built with qhull.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

namespace cmg::sim {

struct ConvexPiece {
  std::vector<Eigen::Vector3d> vertices;  ///< hull vertices only
  std::vector<Eigen::Vector3i> faces;     ///< outward (counter-clockwise seen from outside)
  std::vector<Eigen::Vector4d> planes;    ///< (n, d): inside iff n.x <= d; one per distinct facet
  Eigen::AlignedBox3d box;

  /// max over planes of n.x - d: <= 0 inside; a lower bound of the distance when outside.
  double plane_distance(const Eigen::Vector3d& p) const;
  double volume() const;
  double area() const;
  /// Smallest extent over the facet normals (0 for a flat hull).
  double min_width() const;
};

/// Convex hull of the points, or nothing when they are (nearly) flat: thinner than `min_width`
/// along some facet normal, or qhull cannot make a 3-D simplex.
std::optional<ConvexPiece> convex_hull(const std::vector<Eigen::Vector3d>& points,
                                       double min_width = 1e-7);

/// Part of triangle abc that lies in the piece shrunk by `erosion` (every plane moved inward);
/// true iff that part is non-empty, i.e. some point of the triangle is at least `erosion` deep.
bool triangle_enters(const ConvexPiece& piece, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, double erosion);

}  // namespace cmg::sim
