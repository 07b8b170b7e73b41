#pragma once
// Exact point depth, the quantity the planner's F(q) bounds from a sample set and a grid: the
// deepest point of either part's surface inside the other at a pose, from dense area samples
// plus every vertex, with brute-force distance to the nearby triangles (bucketed). Signs: the
// grid's reading where it settles them, at the surface a nearby point's reading carried along a
// segment that meets no triangle (closed meshes), else the winding number. A reference for the
// path check and repair (planner/postprocess/exact_repair.h) and the analysis tools, not used by
// the search (only the points the grid puts near the deepest one are evaluated exactly).
#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "models/pose.h"

#include "planner/geometry/configuration.h"
#include "planner/geometry/problem_setup.h"

namespace cmg {

/// A mesh's triangles bucketed in cubic cells: cell c lists every triangle whose bounding box,
/// grown by `reach`, meets c, so the triangles within `reach` of any point of c are all listed.
struct TriangleBuckets {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double cell = 0.0, reach = 0.0;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<std::uint32_t> offsets;  ///< per cell (x fastest) + 1: CSR into `triangles`
  std::vector<std::uint32_t> triangles;
  /// Per mesh triangle: the centre and radius of a sphere holding it (skips far triangles).
  std::vector<Eigen::Vector4d> spheres;
  TriangleBuckets() = default;
  TriangleBuckets(const Mesh& mesh, double reach);
  /// The triangles listed for the cell of p, or null (with count 0) outside the cells.
  const std::uint32_t* near(const Eigen::Vector3d& p, std::size_t& count) const;
};

/// One part's dense points in spatially compact groups (median splits, at most 32 points) with
/// bounding spheres, so that a whole group the other part's grid puts far from contact is skipped.
struct PointClusters {
  struct Cluster {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = 0.0;
    std::uint32_t begin = 0, end = 0;  ///< range of `order`
  };
  std::vector<std::uint32_t> order;  ///< point indices, cluster by cluster
  std::vector<Cluster> clusters;
  PointClusters() = default;
  explicit PointClusters(const std::vector<Eigen::Vector3d>& points);
};

struct DensePoints {
  std::vector<Eigen::Vector3d> moving;  ///< centroid frame, normalized: area samples, then vertices
  std::vector<Eigen::Vector3d> fixed;   ///< world frame, normalized: area samples, then vertices
  int area_samples = 0;                 ///< per part
  PointClusters moving_clusters, fixed_clusters;
  TriangleBuckets static_buckets, moving_buckets;  ///< each part's triangles, reach 0.01
  /// No open, non-manifold or misoriented edges: exact_depth may carry a point's winding-number
  /// sign to nearby points along segments that meet no triangle.
  bool static_closed = false, moving_closed = false;
};
/// `seed` picks the area samples (the moving part's seed; the static part's is seed + 1).
DensePoints dense_points(const PreparedProblem& pp, int area_samples, std::uint64_t seed = 101);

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
/// A dense point's value in the other part's grid at a pose.
struct GridReading {
  float grid = 0.0f;
  bool moving = true;  ///< a point of DensePoints::moving (else of ::fixed)
  std::uint32_t index = 0;
};
/// Every dense point (both parts) whose grid value at q is below `limit`, or, when `limit` is
/// NaN, below (lowest value) + `window`; `lowest` is set to the lowest value over all points
/// whenever some point is returned. Clusters are skipped by the grid's Lipschitz bound (exact:
/// the result is that of evaluating every point), in increasing order of their bounds.
std::vector<GridReading> low_readings(const PreparedProblem& pp, const DensePoints& d,
                                      const Config& q, float limit, float window, float& lowest);

/// Only points whose grid value is within `window` of the lowest grid value are evaluated exactly,
/// so the result is exact for the deepest point as long as the grid errs by less than `window`
/// (the same premise lets the grid's reading settle the sign of points farther than `window`).
/// A pose the grid calls separated (lowest value > 0) gets the smallest unsigned distance of those
/// points, positive: a penetration shallower than the grid's error there is not looked for.
ExactDepth exact_depth(const PreparedProblem& pp, const DensePoints& d, const Config& q,
                       double window = 0.0025);

/// A dense point deeper than a threshold at a pose, with its constraint row: d(depth)/d(chart)
/// from the other part's grid gradient at the point (the direction that separates it; the grid's
/// gradient is a good direction even where its value is off by its O(h) error).
struct ExactContact {
  double depth = 0.0;  ///< exact signed distance, negative
  bool moving_point = true;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< in its part's frame (moving: centroid)
  ConstraintRow row = ConstraintRow::Zero();
};
/// Every dense point whose exact depth is below `below` (< 0) at q. Candidates are the points the
/// grid reads below `below + window`, so none is missed while the grid errs by less than `window`.
std::vector<ExactContact> exact_contacts(const PreparedProblem& pp, const DensePoints& d,
                                         const Config& q, double below, double window = 0.0025);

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
  bool interrupted = false;      ///< stopped by the caller's flag: the other fields are not set
  double seconds = 0.0;
};
/// `poses` in the normalized frame (moving centroid). Parallel over poses (OpenMP, `threads`;
/// 0 = all cores); the result does not depend on the thread count. Once `stop` is set (Ctrl-C)
/// no pose is started.
ExactPathCheck exact_path_check(const PreparedProblem& pp, const std::vector<Pose>& poses,
                                const ExactPathConfig& config, int threads = 0,
                                const std::atomic<bool>* stop = nullptr);

}  // namespace cmg
