#pragma once
// The deepest surface point of either part inside the other at a pose, on the original meshes
// (sim::MeshQuery: exact distance, pseudonormal sign), independent of the planner's grid and of
// its exact-depth code. This is the quantity delta bounds. Replay uses it to judge the poses where
// a convex-piece depth (FCL's EPA, MuJoCo) exceeds delta + bulge: a piece pair's depth is the
// shortest translation that separates the two pieces, which can exceed every point's depth: two
// bars w wide crossing in a w x w x 0.9 w block need a 0.9 w translation, while no point is more
// than w / 2 deep (tests/test_sim_point_depth.cpp). So it does not fail a path alone
// (docs/replay.md).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "models/mesh.h"
#include "sim/mesh_query.h"

namespace cmg::sim {

struct PointDepthConfig {
  int area_samples = 100000;  ///< per part, plus every vertex; 0 = off
  std::uint64_t seed = 211;   ///< not the planner's sample seeds: other points than its own
};

struct PointDepthResult {
  /// Smallest signed distance (negative: the deepest point's depth) over the points inside the
  /// other part's bounding box (a point outside it is outside the part); +infinity if none.
  double clearance = 0.0;
  bool moving_point = true;  ///< the deepest point is on the moving part (else the static one)
  Eigen::Vector3d world = Eigen::Vector3d::Zero();  ///< where it is at the pose
};

class PointDepth {
 public:
  /// Both meshes in the same units; static in the world frame, moving in its own frame.
  /// Throws InputError for area_samples < 1 or a zero-area mesh.
  PointDepth(const Mesh& static_mesh, const Mesh& moving_mesh, const PointDepthConfig& config);

  /// Branch and bound over spheres of points: a sphere of radius r whose centre has signed
  /// distance s holds no point below s - r (the signed distance to a closed surface is
  /// 1-Lipschitz), so spheres are opened lowest bound first and the rest are skipped once their
  /// bound exceeds the deepest point found. Exact: the same result as brute_force() (tested) for
  /// closed meshes, at a small share of its queries on a pose in contact. Thread-safe, one thread.
  PointDepthResult at(const Eigen::Isometry3d& moving_pose) const;
  /// Every in-box point queried (OpenMP over the points, `threads`, 0 = all cores, when called
  /// outside a parallel region); the reference at() is tested against.
  PointDepthResult brute_force(const Eigen::Isometry3d& moving_pose, int threads = 0) const;

  std::size_t points() const { return moving_points_.size() + static_points_.size(); }

 private:
  /// A binary tree over one part's points (median splits, leaves of at most 32), each node a
  /// contiguous range of `points` with a bounding sphere.
  struct PointTree {
    struct Node {
      Eigen::Vector3d centre;
      double radius = 0.0;
      int begin = 0, end = 0;  ///< range of points
      int left = -1, right = -1;
    };
    std::vector<Node> nodes;
    std::vector<Eigen::Vector3d> points;  ///< reordered
    std::vector<std::size_t> index;       ///< each point's result index (moving first, then static)
  };
  static PointTree build_tree(const std::vector<Eigen::Vector3d>& points, std::size_t offset);
  /// The result for the deepest point `index` (moving first, then static) at `pose`.
  PointDepthResult result(double clearance, std::size_t index, const Eigen::Isometry3d& pose) const;

  MeshQuery static_query_, moving_query_;
  Eigen::AlignedBox3d static_box_, moving_box_;
  std::vector<Eigen::Vector3d> moving_points_;  ///< moving frame
  std::vector<Eigen::Vector3d> static_points_;  ///< world frame
  PointTree moving_tree_, static_tree_;
};

}  // namespace cmg::sim
