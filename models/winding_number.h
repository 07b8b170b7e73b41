#pragma once
// Generalized winding number of a triangle soup (Jacobson, Kavan, Sorkine-Hornung 2013), with the
// paper's exact hierarchical evaluation: a bounding-volume tree whose nodes store the boundary of
// their patch, so a query outside a node's box sums the solid angles of a small cap instead of
// the node's triangles.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "models/mesh.h"

namespace cmg {

/// Signed solid angle of triangle (a, b, c) at the origin, divided by 4 pi (Van Oosterom and
/// Strackee). Positive when the origin is on the inner side of a counter-clockwise triangle.
double triangle_winding(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c);

/// Winding number queries against one mesh (kept by reference: it must outlive the tree). About 1
/// inside a closed outward-oriented surface, 0 outside, 1/2 on it; for open or overlapping surfaces
/// a smooth, robust inside measure (inside iff >= 1/2). Exact up to rounding: the caps replace a
/// patch only where the patch and its cap bound no volume containing the query point.
class WindingNumberTree {
 public:
  explicit WindingNumberTree(const Mesh& mesh);
  /// Sum over triangles of their solid angle at p, divided by 4 pi.
  double operator()(const Eigen::Vector3d& p) const;

  /// Total length of the mesh's boundary: edges whose uses do not cancel (open edges, odd
  /// non-manifold ones, misoriented ones twice). 0 for a closed oriented surface.
  double boundary_length() const { return boundary_length_; }
  /// Distance from p to the nearest boundary edge (+inf without a boundary). Off the surface,
  /// |grad w(p)| <= boundary_length() / (4 pi d^2) with d the boundary distance along the way
  /// (the solid angle's gradient is the Biot-Savart field of the boundary curve).
  double boundary_distance(const Eigen::Vector3d& p) const;

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int first = 0, count = 0;           // triangle range in order_ (leaves)
    int left = -1, right = -1;          // children (inner nodes)
    int cap_first = 0, cap_count = -1;  // boundary edges in cap_a_/cap_b_; -1: no cheaper cap
    Eigen::Vector3d apex = Eigen::Vector3d::Zero();  // fan apex of the cap: the box centre
  };
  int build(int first, int count);
  // Boundary edges a->b of the triangles order_[first, first + count).
  void boundary(int first, int count, std::vector<Eigen::Vector3d>& a,
                std::vector<Eigen::Vector3d>& b) const;
  void make_cap(Node& node);
  double query(int node, const Eigen::Vector3d& p) const;

  const Mesh& mesh_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> cap_a_, cap_b_;  // boundary edges a->b of the nodes' patches
  std::vector<Eigen::Vector3d> centroids_;
  double margin_ = 0.0;  // a query this far outside a node's box may use its cap
  std::vector<Eigen::Vector3d> boundary_a_, boundary_b_;  // the whole mesh's boundary edges
  double boundary_length_ = 0.0;
};

}  // namespace cmg
