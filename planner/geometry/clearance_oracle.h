#pragma once
// The clearance oracle F_{M2->M1}(q) of the CMG-RRT paper (section 2.4): the smallest signed
// distance of the moving part's surface samples, placed at q, in the static part's SDF grid.
// Optionally also the reverse direction (static samples in the moving part's SDF), which catches
// sharp static features poking between moving samples.
//
// Speed: samples are ordered by recursive median splits into clusters (32 points) and groups (16
// clusters) with bounding spheres. A sphere of radius r whose centre reads G(c) holds only values
// >= G(c) - min(L r, r + 2 eps): L is the interpolant's Lipschitz bound measured by the grid, and
// the second form uses the true distance's 1-Lipschitz property with the grid's guaranteed error
// eps = sqrt(3) h (docs/oracle.md). Before any grid read, spheres are tested against the grid's
// SurfaceBoxes (per value level: a bounding box and occupied bricks of the cells at or below
// it; for level 0 also a coarse distance field to those cells), which settle separated parts
// exactly. Whole clusters are skipped when a bound decides the
// query. All queries are exact with respect to the grid (skips are never approximations), const,
// thread-safe, allocation-free.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "planner/geometry/configuration.h"
#include "planner/geometry/sdf_grid.h"

namespace cmg {

struct OracleConfig {
  double delta = 0.005;  ///< allowance: valid iff F(q) > -delta; contacts: |d| < delta
  bool reverse = true;   ///< also check static samples in the moving part's SDF (if given)
  /// The level set the oracle works around (normalized): every value it returns or compares is
  /// the grids' G - offset, so F, contacts, certified motions and everything built on them see
  /// the surface G = offset as "the" surface. 0 (default): the parts' surfaces. Strict mode sets
  /// margin + delta, so that valid (F > -delta) means G > margin (docs/planner.md "Strict mode").
  /// A constant shift changes no Lipschitz, skip or surface-box bound: thresholds move, the
  /// grids' values and all bounds on them stay as they are.
  double offset = 0.0;
};

/// One contact: a sample within delta of the other part's surface, with its constraint row
/// d(distance)/d(chart coordinates) at q.
struct Contact {
  int sample = 0;         ///< index into the oracle's (spatially ordered) sample array
  float distance = 0.0f;  ///< signed distance at q
  Eigen::Vector3f point = Eigen::Vector3f::Zero();   ///< world position of the sample at q
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  ///< SDF gradient at that point (world)
  ConstraintRow row = ConstraintRow::Zero();         ///< gradient w.r.t. (x,y,z,roll,pitch,yaw)
  /// A static sample in the moving part's grid (reverse direction): `sample` indexes the
  /// reverse samples, `normal` is the direction the moving part must move to clear it.
  bool reverse = false;
};

/// A sample set with its bounding-sphere hierarchy, in the frame of the part it lies on.
class SampleHierarchy {
 public:
  static constexpr int kClusterSize = 32;
  static constexpr int kGroupSize = 16;  ///< clusters per group

  SampleHierarchy() = default;
  explicit SampleHierarchy(const std::vector<Eigen::Vector3f>& points);

  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }
  /// Structure-of-arrays copy for the vectorized kernels, padded to whole clusters by repeating
  /// each cluster's last point.
  const float* xs() const { return xs_.data(); }
  const float* ys() const { return ys_.data(); }
  const float* zs() const { return zs_.data(); }

  struct Sphere {
    Eigen::Vector3f center;
    float radius;
    int begin, end;  ///< point range (cluster) or cluster range (group)
  };
  const std::vector<Sphere>& clusters() const { return clusters_; }
  const std::vector<Sphere>& groups() const { return groups_; }
  const Sphere& root() const { return root_; }

  /// Oriented bounding box of all points (principal axes): tighter than the root sphere for
  /// elongated or flat parts, so it separates more poses before any group is looked at.
  struct Box {
    Eigen::Vector3f center = Eigen::Vector3f::Zero();
    Eigen::Matrix3f axes = Eigen::Matrix3f::Identity();  ///< orthonormal columns
    Eigen::Vector3f half = Eigen::Vector3f::Zero();      ///< half extents along the columns
  };
  const Box& box() const { return box_; }
  /// Unique per construction (copies share it): with the grid's address it keys the values the
  /// oracle keeps per thread, so a new sample set at a freed set's address is never mistaken
  /// for it.
  std::uint64_t id() const { return id_; }

 private:
  std::uint64_t id_ = 0;
  std::vector<Eigen::Vector3f> points_;
  std::vector<float> xs_, ys_, zs_;
  std::vector<Sphere> clusters_;
  std::vector<Sphere> groups_;
  Sphere root_{};
  Box box_;
};

/// Per-thread work counters of the oracle (cheap, always on): how many queries, sphere tests and
/// sample evaluations this thread has done. Planners read them for their reports.
struct OracleCounters {
  std::uint64_t queries = 0;
  std::uint64_t sphere_tests = 0;  ///< sphere bounds that read a grid (coarse or fine)
  std::uint64_t box_tests = 0;     ///< sphere-vs-SurfaceBoxes tests (no grid read)
  std::uint64_t points = 0;
  /// Of `points`, values read back at the start of a motion where the previous one (on this
  /// thread) ended, not evaluated again (certify_motion).
  std::uint64_t reused_points = 0;
};
OracleCounters& oracle_counters();

/// Every 4th node of an SdfGrid: small enough to stay in cache, used to bound large spheres
/// (root and groups) before touching the full grid. Guarantee: |value - d| <= error.
struct CoarseGrid {
  static constexpr int kFactor = 4;
  std::vector<float> data;
  int nx = 0, ny = 0, nz = 0;
  float error = 0.0f;  ///< coarse interpolation error + fine node error
  /// Per coarse cell (x fastest, (nx-1)(ny-1)(nz-1) bytes): max |G - Gc| over the cell (G the
  /// fine interpolant, Gc the coarse one), rounded up to a multiple of deviation_unit. On each
  /// fine cell G - Gc is trilinear, so the maximum is at one of the cell's fine nodes.
  std::vector<std::uint8_t> cell_deviation;
  float deviation_unit = 0.0f;  ///< (max deviation over all cells) / 255
  /// |G - Gc| <= this on coarse cell (i, j, k) (with float slack for evaluating both).
  float deviation_at(int i, int j, int k) const {
    return cell_deviation[(static_cast<std::size_t>(k) * (ny - 1) + j) * (nx - 1) + i] *
               deviation_unit +
           1e-5f;
  }
  CoarseGrid() = default;
  explicit CoarseGrid(const SdfGrid& fine);
};

/// Exact bounds without any Lipschitz constant or grid read. For levels tau_0 = 0 and
/// tau_k = h 2^(k-1):
///  * box k: the index-space bounding box of every grid cell with a corner value <= tau_k (+ float
///    slack), faces on the grid's boundary pushed to infinity;
///  * bricks (levels < kBrickLevels): which bricks of kBrick^3 cells hold such a cell, as 3-D
///    prefix sums, so any box of bricks is counted with 8 reads;
///  * reach (level 0 only): at every kReachStep-th node of each axis, the distance (index units,
///    rounded down, at most 255) to the nearest cell with a corner value <= tau_0 (+ slack).
///    Distance to a set is 1-Lipschitz, so a sphere centred at c (clamped to the grid) whose
///    radius is below reach(n) - |c - n| for the lattice node n nearest to c touches no such
///    cell: one byte read settles a sphere of any radius (docs/oracle.md).
/// A trilinear value is a convex combination of its cell's corners, so outside box k (outside the
/// occupied bricks) every value exceeds tau_k; points outside the grid read their clamped point
/// plus a non-negative distance, hence the infinite boundary faces and the clamped brick range.
/// A sphere that misses box k or touches no occupied brick holds only values > tau_k.
struct SurfaceBoxes {
  static constexpr int kBrick = 8;
  static constexpr int kBrickLevels = 9;
  static constexpr int kReachStep = 4;
  std::vector<float> levels;                          ///< ascending
  std::vector<Eigen::Vector3f> lo, hi;                ///< box k in index space (empty: lo > hi)
  Eigen::Vector3i cells = Eigen::Vector3i::Zero();    ///< cells per axis (dims - 1)
  Eigen::Vector3i bricks = Eigen::Vector3i::Zero();   ///< bricks per axis
  std::vector<std::vector<std::uint32_t>> prefix;     ///< per level, (bricks + 1)^3 prefix sums
  Eigen::Vector3i lattice = Eigen::Vector3i::Zero();  ///< reach nodes per axis
  std::vector<std::uint8_t> reach;                    ///< level 0, x fastest
  SurfaceBoxes() = default;
  explicit SurfaceBoxes(const SdfGrid& grid);
  /// The smallest level >= t (its box decides "> t"), or levels.size() if none.
  int level_for(float t) const {
    return static_cast<int>(std::lower_bound(levels.begin(), levels.end(), t) - levels.begin());
  }
  /// True iff the sphere (index-space centre u, radius in index units) misses box k.
  bool misses(int k, const Eigen::Vector3f& u, float radius) const {
    const Eigen::Vector3f d = (lo[k] - u).cwiseMax(u - hi[k]).cwiseMax(0.0f);
    const float r = slack_radius(radius);
    return d.squaredNorm() > r * r;
  }
  /// True iff the sphere's bounding box (clamped to the grid) touches no brick occupied at level
  /// k; false for levels without bricks and for non-finite centres.
  bool misses_bricks(int k, const Eigen::Vector3f& u, float radius) const;
  /// True iff the reach field shows that the sphere touches no cell of level 0 (so every value
  /// on it is > 0); false for non-finite centres.
  bool misses_reach(const Eigen::Vector3f& u, float radius) const;
  /// True iff the oriented box (index-space centre u, unit axes `axes`, half extents `half` in
  /// index units) misses box k: a separating axis among the six face normals (a subset of the
  /// full test, so "true" is always right). Axes of the oriented box are skipped while box k has
  /// an infinite face.
  bool misses_oriented(int k, const Eigen::Vector3f& u, const Eigen::Matrix3f& axes,
                       const Eigen::Vector3f& half) const;
  /// Largest level whose box the sphere misses (every value on it is greater), or -inf. The
  /// boxes are nested, so "misses" is monotone in the level: binary search.
  float lower_bound(const Eigen::Vector3f& u, float radius) const {
    int lo_k = 0, hi_k = static_cast<int>(levels.size());  // misses(< lo_k), !misses(>= hi_k)
    while (lo_k < hi_k) {
      const int mid = (lo_k + hi_k) / 2;
      if (misses(mid, u, radius))
        lo_k = mid + 1;
      else
        hi_k = mid;
    }
    return lo_k == 0 ? -std::numeric_limits<float>::infinity() : levels[lo_k - 1];
  }
  /// The radius with the float slack of a transformed centre (index units).
  static float slack_radius(float radius) { return radius * (1.0f + 1e-5f) + 1e-3f; }
};

inline bool SurfaceBoxes::misses_oriented(int k, const Eigen::Vector3f& u,
                                          const Eigen::Matrix3f& axes,
                                          const Eigen::Vector3f& half) const {
  // Projection radius of the oriented box on world axis j: sum_i half_i |axes(j, i)|.
  const Eigen::Vector3f reach_world = axes.cwiseAbs() * half;
  for (int j = 0; j < 3; ++j) {
    const float r = slack_radius(reach_world[j]);
    if (u[j] - r > hi[k][j] || u[j] + r < lo[k][j]) return true;
  }
  if (!(lo[k].allFinite() && hi[k].allFinite())) return false;
  const Eigen::Vector3f c = 0.5f * (lo[k] + hi[k]), e = 0.5f * (hi[k] - lo[k]);
  const Eigen::Vector3f gap = (axes.transpose() * (u - c)).cwiseAbs();
  const Eigen::Vector3f box_reach = axes.transpose().cwiseAbs() * e;
  for (int i = 0; i < 3; ++i)
    if (gap[i] > slack_radius(box_reach[i] + half[i])) return true;
  return false;
}

inline bool SurfaceBoxes::misses_reach(const Eigen::Vector3f& u, float radius) const {
  if (reach.empty() || !u.allFinite()) return false;
  // Outside the grid a point reads its clamped point plus a distance, and clamping does not
  // lengthen distances: the clamped sphere lies in the sphere of the same radius at clamp(u).
  const Eigen::Vector3f c = u.cwiseMax(0.0f).cwiseMin(cells.cast<float>());
  int a[3];
  for (int d = 0; d < 3; ++d)
    a[d] = std::min(static_cast<int>(c[d] * (1.0f / kReachStep) + 0.5f), lattice[d] - 1);
  const float off = (c - kReachStep * Eigen::Vector3f(a[0], a[1], a[2])).norm() * (1.0f + 1e-5f);
  const std::uint8_t r =
      reach[(static_cast<std::size_t>(a[2]) * lattice[1] + a[1]) * lattice[0] + a[0]];
  return off + slack_radius(radius) < static_cast<float>(r);
}

inline bool SurfaceBoxes::misses_bricks(int k, const Eigen::Vector3f& u, float radius) const {
  if (k >= static_cast<int>(prefix.size()) || !u.allFinite()) return false;
  const float r = slack_radius(radius);
  int b0[3], b1[3];
  for (int a = 0; a < 3; ++a) {
    // Cells that hold a point of the clamped bounding box: min(floor(x), cells - 1).
    const float top = static_cast<float>(cells[a]);
    const int c0 = std::min(static_cast<int>(std::clamp(u[a] - r, 0.0f, top)), cells[a] - 1);
    const int c1 = std::min(static_cast<int>(std::clamp(u[a] + r, 0.0f, top)), cells[a] - 1);
    b0[a] = c0 / kBrick;
    b1[a] = c1 / kBrick + 1;
  }
  const std::uint32_t* p = prefix[k].data();
  const std::size_t sx = 1, sy = bricks.x() + 1, sz = sy * (bricks.y() + 1);
  auto at = [&](int x, int y, int z) { return p[z * sz + y * sy + x * sx]; };
  const std::int64_t count = std::int64_t(at(b1[0], b1[1], b1[2])) - at(b0[0], b1[1], b1[2]) -
                             at(b1[0], b0[1], b1[2]) - at(b1[0], b1[1], b0[2]) +
                             at(b0[0], b0[1], b1[2]) + at(b0[0], b1[1], b0[2]) +
                             at(b1[0], b0[1], b0[2]) - at(b0[0], b0[1], b0[2]);
  return count == 0;
}

class ClearanceOracle {
 public:
  /// `static_sdf` is the static part's grid (world frame); `moving_samples` lie on the moving
  /// part in its own frame. The optional `moving_sdf` (moving frame) and `static_samples` (world
  /// frame) enable the reverse direction.
  ClearanceOracle(std::shared_ptr<const SdfGrid> static_sdf,
                  const std::vector<Eigen::Vector3f>& moving_samples, OracleConfig config = {},
                  std::shared_ptr<const SdfGrid> moving_sdf = nullptr,
                  const std::vector<Eigen::Vector3f>& static_samples = {});

  /// F(q): exact minimum over the moving samples of the static grid's value.
  double clearance(const Eigen::Isometry3d& pose) const;
  double clearance(const Config& q) const { return clearance(config_to_isometry(q)); }
  /// Reverse direction: minimum over static samples in the moving part's grid (+inf if absent).
  double reverse_clearance(const Eigen::Isometry3d& pose) const;
  /// min(clearance, reverse_clearance) when the reverse direction is enabled.
  double combined_clearance(const Eigen::Isometry3d& pose) const;

  /// F(q) > threshold, deciding as early as possible (both directions when enabled).
  bool is_above(const Eigen::Isometry3d& pose, double threshold) const;
  /// Forward direction only (moving samples in the static grid): F_{M2->M1}(q) > threshold.
  bool is_above_forward(const Eigen::Isometry3d& pose, double threshold) const;
  /// Reverse direction only (static samples in the moving grid); true when it is disabled.
  bool is_above_reverse(const Eigen::Isometry3d& pose, double threshold) const;
  /// Validity in the delta-free space: F(q) > -delta.
  bool is_valid(const Eigen::Isometry3d& pose) const { return is_above(pose, -config_.delta); }
  bool is_valid(const Config& q) const { return is_valid(config_to_isometry(q)); }

  /// Appends the contacts of the moving samples (|d| < delta) at chart point q to `out`
  /// (cleared first; reserve it once to avoid allocation). Returns the number found.
  /// `frame` re-expresses the world: q is a chart point in a frame rotated by `frame` relative to
  /// the oracle's (pose in the oracle's frame = frame^T * T(q)); rows and normals are then in
  /// that rotated frame and chart.
  std::size_t contacts(const Config& q, std::vector<Contact>& out,
                       const Eigen::Matrix3d& frame = Eigen::Matrix3d::Identity()) const {
    return samples_in_band(q, out, -config_.delta, config_.delta, frame);
  }
  /// Like contacts(), for the samples with low < d < high (e.g. every penetrating sample).
  std::size_t samples_in_band(const Config& q, std::vector<Contact>& out, double low, double high,
                              const Eigen::Matrix3d& frame = Eigen::Matrix3d::Identity()) const;

  /// Appends (does not clear) the reverse direction's samples with low < d < high: static
  /// samples in the moving part's grid, with rows d(d)/dq in the same chart (nothing when the
  /// reverse direction is off).
  std::size_t append_reverse_in_band(
      const Config& q, std::vector<Contact>& out, double low, double high,
      const Eigen::Matrix3d& frame = Eigen::Matrix3d::Identity()) const;

  /// Certifies a motion: true iff every sample (both directions when enabled) stays above
  /// -delta for every t in [0, 1] of pose_at(t), a motion along which any moving-frame point p
  /// travels at most dt + |p| * dtheta (a chart segment: dt = |translation change|,
  /// dtheta = rotation_travel_bound of the angle changes). Clusters and then single samples whose
  /// end values already clear -delta by the Lipschitz bound over their own travel are settled at
  /// once; only the rest are bisected, down to a travel of `resolution` (then the motion is
  /// rejected). A motion with an end or a length beyond kMaxCertifiedReach is rejected too:
  /// float positions there overflow the bounds (a NaN radius read out of range) and one ulp of
  /// t moves the part by more than any resolution.
  static constexpr double kMaxCertifiedReach = 1e12;
  bool certify_motion(const std::function<Eigen::Isometry3d(double)>& pose_at, double dt,
                      double dtheta, double resolution) const;

  const OracleConfig& config() const { return config_; }
  /// Moves the level set (OracleConfig::offset) between searches: strict mode raises its margin
  /// when a path fails the FCL certificate. Not while other threads query.
  void set_offset(double offset);
  const SdfGrid& static_sdf() const { return *static_sdf_; }
  const SampleHierarchy& moving_samples() const { return moving_; }
  const SampleHierarchy& reverse_samples() const { return reverse_; }
  const SdfGrid& moving_sdf() const { return *moving_sdf_; }  ///< only when has_reverse()
  const SurfaceBoxes& static_boxes() const { return static_boxes_; }
  const SurfaceBoxes& moving_boxes() const { return moving_boxes_; }
  bool has_reverse() const { return moving_sdf_ && !reverse_.points().empty() && config_.reverse; }

 private:
  std::shared_ptr<const SdfGrid> static_sdf_;
  std::shared_ptr<const SdfGrid> moving_sdf_;
  CoarseGrid static_coarse_;
  CoarseGrid moving_coarse_;
  SurfaceBoxes static_boxes_;
  SurfaceBoxes moving_boxes_;
  SampleHierarchy moving_;   ///< moving samples, moving frame
  SampleHierarchy reverse_;  ///< static samples, world frame
  OracleConfig config_;
};

}  // namespace cmg
