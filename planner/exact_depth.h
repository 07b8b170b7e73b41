#pragma once
// Exact point depth, the quantity the planner's F(q) bounds from a sample set and a grid: the
// deepest point of either part's surface inside the other at a pose, from dense area samples
// plus every vertex, with brute-force distance to the triangles and the winding-number sign. A
// reference for analysis tools (slow: only the points the grid puts near the deepest one are
// evaluated exactly), not used by the planner.
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "models/pose.h"

#include "planner/configuration.h"
#include "planner/problem_setup.h"

namespace cmg {

struct DensePoints {
  std::vector<Eigen::Vector3d> moving;  ///< centroid frame, normalized: area samples, then vertices
  std::vector<Eigen::Vector3d> fixed;   ///< world frame, normalized: area samples, then vertices
  int area_samples = 0;                 ///< per part
};
DensePoints dense_points(const PreparedProblem& pp, int area_samples);

struct ExactDepth {
  double depth = 0.0;        ///< signed: negative = penetration (normalized units)
  bool moving_point = true;  ///< the deepest point is on the moving part (else on the static one)
  std::size_t index = 0;     ///< into DensePoints::moving or ::fixed
  Eigen::Vector3d world = Eigen::Vector3d::Zero();  ///< where it is at the pose (normalized)
  double grid_dense = 0.0;  ///< lowest grid value over the dense points (sample-set error removed)
  bool vertex(const DensePoints& d) const {
    return index >= static_cast<std::size_t>(d.area_samples);
  }
};
/// Only points whose grid value is within `window` of the lowest grid value are evaluated exactly,
/// so the result is exact for the deepest point as long as the grid errs by less than `window`.
/// A pose the grid calls separated (lowest value > 0) gets the smallest unsigned distance of those
/// points, positive: a penetration shallower than the grid's error there is not looked for.
ExactDepth exact_depth(const PreparedProblem& pp, const DensePoints& d, const Config& q,
                       double window = 0.0025);

/// The exact check of a planned path (`cmg plan`, report key "exact_check").
struct ExactPathConfig {
  int area_samples = 100000;  ///< per part, plus every vertex; 0 = no check
  /// Only poses whose planner clearance F is below -check_below x delta are checked: exceeding
  /// delta elsewhere would take a grid error above (1 - check_below) x delta = 0.0035 at the
  /// default delta, 1.6x the largest measured, 0.0021 (docs/oracle.md, "Grid error against exact
  /// depth").
  double check_below = 0.3;
};
struct ExactPathCheck {
  double min_depth = INFINITY;  ///< normalized; INFINITY when no pose needed a check
  std::size_t worst_pose = 0;   ///< index into the poses
  std::size_t poses_checked = 0;
  double max_grid_excess = 0.0;  ///< largest F(q) - exact over the checked poses
  double seconds = 0.0;
};
/// `poses` in the normalized frame (moving centroid). Parallel over poses (OpenMP, `threads`;
/// 0 = all cores); the result does not depend on the thread count.
ExactPathCheck exact_path_check(const PreparedProblem& pp, const std::vector<Pose>& poses,
                                const ExactPathConfig& config, int threads = 0);

}  // namespace cmg
