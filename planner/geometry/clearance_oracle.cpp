#include "planner/geometry/clearance_oracle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "models/error.h"
#include "planner/geometry/oracle_kernels.h"

namespace cmg {

OracleCounters& oracle_counters() {
  thread_local OracleCounters counters;
  return counters;
}

namespace {

using oracle_detail::cluster_values;
using oracle_detail::GridContext;
using oracle_detail::IndexPose;

// Scratch of at least n (bound, index) pairs: on the stack for the usual sizes, else per thread.
template <int kStack>
struct OrderBuffer {
  std::pair<float, int> stack[kStack];
  std::pair<float, int>* data;
  explicit OrderBuffer(std::size_t n) : data(stack) {
    thread_local std::vector<std::pair<float, int>> heap;
    if (n > kStack) {
      if (heap.size() < n) heap.resize(n);
      data = heap.data();
    }
  }
};

// True iff every sample's value exceeds `threshold`, descending the sphere hierarchy. Each
// sphere is first tested against the grid's surface box for the threshold (a few flops, no grid
// read), so separated parts exit at the root or after one pass over the groups; the most
// penetrated groups are visited first so invalid configurations exit early.
bool all_above(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose,
               float threshold) {
  ++oracle_counters().queries;
  if (s.size() == 0) return true;
  const int level = g.boxes.level_for(threshold);
  const auto& root = s.root();
  const Eigen::Vector3f ru = pose(root.center);
  // Cheapest first: the root sphere against the box, then the oriented box (flops only), then
  // the reach byte and the bricks (memory reads, often cache misses after other work).
  if (g.aabb_clear(level, ru, root.radius) || g.oriented_clear(level, s.box(), pose) ||
      g.reach_clear(level, ru, root.radius) || g.bricks_clear(level, ru, root.radius))
    return true;
  // At level 0 the reach field has already tested the root about as tightly as its coarse and
  // fine centre bounds would (both lose about r + 4 cells): skip those reads.
  if (level != 0 && g.sphere_bounds(ru, root.radius, threshold, level).lower > threshold)
    return true;
  const auto& groups = s.groups();
  const auto& clusters = s.clusters();
  // Groups that miss the box are settled; the rest are bounded from the (cache-resident) coarse
  // grid only, and visited in the order of that bound. The fine grid is read per group when its
  // turn comes, so a deep overlap exits after one group instead of reading every group's centre.
  OrderBuffer<256> buffer(groups.size());
  std::pair<float, int>* order = buffer.data;
  int open = 0;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Eigen::Vector3f u = pose(groups[gi].center);
    const float r = groups[gi].radius;
    // Groups: box and reach only (the bricks test a bounding box, which rarely clears what
    // reach does not, and its 8 reads cost more than they save here).
    if (level == 0 ? g.quick_clear(level, u, r) : g.box_clear(level, u, r)) continue;
    const float c = g.coarse_value(u);
    if (c + r + g.coarse_slack <= threshold) return false;  // wholly below: decides at once
    // Centres outside the coarse box are bounded from their clamped point: before, their NaN
    // bound sorted them first, and near-contact 09301 visited far groups before the overlap.
    const float lower = c == c ? c - r - g.coarse_slack : g.coarse_lower_bound_outside(u, r, false);
    if (lower > threshold) continue;
    order[open++] = {lower == lower ? lower : -std::numeric_limits<float>::infinity(),
                     static_cast<int>(gi)};
  }
  std::sort(order, order + open);
  float values[SampleHierarchy::kClusterSize];
  int pending[SampleHierarchy::kGroupSize];
  Eigen::Vector3f pending_u[SampleHierarchy::kGroupSize];
  for (int o = 0; o < open; ++o) {
    const auto& group = groups[order[o].second];
    // Clusters the surface boxes settle cost no grid read; one fine read at the group's centre
    // may settle the rest at once.
    int np = 0;
    for (int c = group.begin; c < group.end; ++c) {
      const Eigen::Vector3f u = pose(clusters[c].center);
      if (g.quick_clear(level, u, clusters[c].radius)) continue;
      pending_u[np] = u;
      pending[np++] = c;
    }
    if (np == 0) continue;
    const Eigen::Vector3f gu = pose(group.center);
    if (np > 1 && g.lower_bound(g.value_index(gu), gu, group.radius) > threshold) continue;
    for (int k = 0; k < np; ++k) {
      const auto& cl = clusters[pending[k]];
      const auto b = g.sphere_bounds(pending_u[k], cl.radius, threshold, level);
      if (b.upper <= threshold) return false;
      if (b.lower > threshold) continue;
      cluster_values(s, cl, pending_u[k], pose, g, values);
      for (int p = 0; p < cl.end - cl.begin; ++p)
        if (!(values[p] > threshold)) return false;
    }
  }
  return true;
}

// A lower bound of G over a sphere that is >= `enough` whenever the surface box of the level
// for `enough` or the coarse grid shows it, or, for centres outside the coarse box, the bricks or
// the fine grid (tried in that order). Inside the coarse box the coarse bound (with the cell's
// deviation) loses at most that deviation (median 0.12 h) against the fine centre's bound, so
// the fine grid is not read there: that read was most of the cost of the clusters' bounds.
float sphere_lower_bound(const GridContext& g, const Eigen::Vector3f& u, float r, float enough) {
  const int level = g.boxes.level_for(enough);
  if (g.quick_clear(level, u, r)) return g.boxes.levels[level];
  const float c = g.coarse_lower_bound(u, r);
  if (c >= enough || g.in_coarse_box(u)) return c;
  if (g.bricks_clear(level, u, r)) return g.boxes.levels[level];
  const float f = g.lower_bound(g.value_index(u), u, r);
  return c > f ? c : f;  // NaN (outside the coarse box) yields f
}

// Exact minimum of the sample values by branch and bound: groups and, inside each, clusters are
// visited in order of their lower bound, and anything whose bound cannot beat the current
// minimum is skipped.
float minimum(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose) {
  ++oracle_counters().queries;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (s.size() == 0) return kInf;
  const auto& groups = s.groups();
  const auto& clusters = s.clusters();
  OrderBuffer<256> group_buffer(groups.size());
  std::pair<float, int>* order = group_buffer.data;
  // Group order from the cheap bounds (surface boxes, coarse grid); the fine grid is read per
  // group only when its turn comes and its bound could still beat the minimum.
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Eigen::Vector3f u = pose(groups[gi].center);
    const float r = groups[gi].radius;
    const float c = g.coarse_lower_bound(u, r);
    order[gi] = {std::max(g.box_lower_bound(u, r), c == c ? c : -kInf), static_cast<int>(gi)};
  }
  std::sort(order, order + groups.size());
  float best = kInf;
  float values[SampleHierarchy::kClusterSize];
  std::pair<float, int> cl_order[SampleHierarchy::kGroupSize];
  Eigen::Vector3f cl_u[SampleHierarchy::kGroupSize];
  for (std::size_t o = 0; o < groups.size() && order[o].first < best; ++o) {
    const auto& group = groups[order[o].second];
    const Eigen::Vector3f gu = pose(group.center);
    if (g.lower_bound(g.value_index(gu), gu, group.radius) >= best) continue;
    int open = 0;
    for (int c = group.begin; c < group.end; ++c) {
      const Eigen::Vector3f u = pose(clusters[c].center);
      const float lb = sphere_lower_bound(g, u, clusters[c].radius, best);
      if (!(lb < best)) continue;
      cl_u[c - group.begin] = u;
      cl_order[open++] = {lb, c};
    }
    std::sort(cl_order, cl_order + open);
    for (int k = 0; k < open && cl_order[k].first < best; ++k) {
      const auto& cl = clusters[cl_order[k].second];
      cluster_values(s, cl, cl_u[cl_order[k].second - group.begin], pose, g, values);
      for (int p = 0; p < cl.end - cl.begin; ++p) best = std::min(best, values[p]);
    }
  }
  return best;
}

// One side of a motion certificate: samples in the other part's grid.
struct MotionSide {
  const SampleHierarchy& samples;
  const GridContext& grid;
  bool reverse;  // samples are static (world); poses are inverted
};

struct PendingPoint {
  int index;
  float v0, v1;  // values at the current sub-interval ends
  float rho;     // radius of its rotational travel
};

// Lower bound of a function on a segment from its values (or lower bounds) a, b at the ends and
// its Lipschitz constant k over the whole segment (k = L x travel): f(t) >= max(a - k t,
// b - k (1 - t)) >= (a + b - k) / 2. Tighter than min(a, b) - k / 2 whenever a != b: one end
// deep in free space then settles more of the segment without bisecting it.
inline float segment_lower(float a, float b, float k) {
  return 0.5f * (a + b - k);
}

// Bisection over the samples that the Lipschitz bound could not settle.
bool certify_points(const MotionSide& side, std::vector<PendingPoint> points, double t0, double t1,
                    const std::function<Eigen::Isometry3d(double)>& pose_at, double dt,
                    double dtheta, float delta, double resolution, const SdfGrid& sdf) {
  const float lipschitz = side.grid.lipschitz;
  while (true) {
    const double scale = t1 - t0;
    std::vector<PendingPoint> open;
    float rho_max = 0;
    for (const auto& p : points) {
      const float travel = static_cast<float>(scale * (dt + p.rho * dtheta));
      if (segment_lower(p.v0, p.v1, lipschitz * travel) > -delta) continue;
      open.push_back(p);
      rho_max = std::max(rho_max, p.rho);
    }
    if (open.empty()) return true;
    if (scale * (dt + rho_max * dtheta) < resolution) return false;
    const double tm = 0.5 * (t0 + t1);
    // An interval one ulp of t wide that still moves a sample by more than the resolution (beside
    // a contact, from a motion of about resolution / 1.1e-16 = 1e11 on) cannot be split: tm
    // rounds to an end, and recursing on the same interval overflowed the stack (`plan --eta
    // 1e20`). Not certified.
    if (!(tm > t0 && tm < t1)) return false;
    Eigen::Isometry3d mid = pose_at(tm);
    if (side.reverse) mid = mid.inverse();
    const IndexPose im(mid, sdf);
    const auto& pts = side.samples.points();
    std::vector<PendingPoint> right = open;
    oracle_counters().points += open.size();
    for (std::size_t i = 0; i < open.size(); ++i) {
      const float vm = side.grid.value_index(im(pts[open[i].index]));
      if (!(vm > -delta)) return false;
      open[i].v1 = vm;
      right[i].v0 = vm;
    }
    if (!certify_points(side, std::move(open), t0, tm, pose_at, dt, dtheta, delta, resolution, sdf))
      return false;
    points = std::move(right);
    t0 = tm;
  }
}

// Cluster values at one pose, kept per thread and side so that a later query at exactly that pose
// (bit for bit) reads them instead of evaluating them again: the same kernel on the same pose gives
// the same floats. Two are kept: where the last certified motion ended (an extension's next step
// starts there) and the last contact band (samples_in_band, at the node an extension step just
// accepted, which its edge then ends at).
struct PoseValues {
  std::uint64_t samples = 0;  ///< SampleHierarchy::id()
  const float* grid = nullptr;
  Eigen::Matrix3f a = Eigen::Matrix3f::Constant(std::numeric_limits<float>::quiet_NaN());
  Eigen::Vector3f b = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  std::uint32_t generation = 1;
  std::vector<std::uint32_t> stamp;  ///< per cluster: == generation iff `values` hold the pose's
  std::vector<float> values;         ///< kClusterSize per cluster

  bool holds(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose) const {
    return samples == s.id() && grid == g.data && a == pose.a && b == pose.b;
  }
  bool has(int cluster) const { return stamp[cluster] == generation; }
  float* slot(int cluster) {
    return values.data() + std::size_t(cluster) * SampleHierarchy::kClusterSize;
  }
  // From now on the values at `pose`, none yet.
  void reset(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose) {
    const std::size_t n = s.clusters().size();
    if (stamp.size() != n || samples != s.id() || grid != g.data) {
      stamp.assign(n, 0);
      values.resize(n * SampleHierarchy::kClusterSize);
    }
    samples = s.id();
    grid = g.data;
    a = pose.a;
    b = pose.b;
    if (++generation == 0) {  // wrapped: no old stamp may match by accident
      std::fill(stamp.begin(), stamp.end(), 0);
      generation = 1;
    }
  }
};

enum class Kept { kMotionEnd, kBand };
PoseValues& kept_values(Kept which, bool reverse) {
  thread_local PoseValues kept[2][2];
  return kept[which == Kept::kBand ? 1 : 0][reverse ? 1 : 0];
}

// Reads a reused cluster's values, counted as points: whether a value is reused depends on which
// thread ran the previous query, and the counted work drives the refinement schedule, which
// must not.
void reuse(const float* from, int count, float* to) {
  std::copy(from, from + SampleHierarchy::kClusterSize, to);
  oracle_counters().points += count;
  oracle_counters().reused_points += count;
}

bool certify_side(const MotionSide& side, const SdfGrid& sdf,
                  const std::function<Eigen::Isometry3d(double)>& pose_at, double dt, double dtheta,
                  float delta, double resolution) {
  const SampleHierarchy& s = side.samples;
  const GridContext& g = side.grid;
  Eigen::Isometry3d a = pose_at(0.0), b = pose_at(1.0);
  constexpr double kReach = ClearanceOracle::kMaxCertifiedReach;
  if (!(dt <= kReach && a.translation().norm() <= kReach && b.translation().norm() <= kReach &&
        std::isfinite(dtheta)))
    return false;
  ++oracle_counters().queries;
  const Eigen::Vector3f origin_a = a.translation().cast<float>();  // moving origin, world
  if (side.reverse) {
    a = a.inverse();
    b = b.inverse();
  }
  const IndexPose ia(a, sdf), ib(b, sdf);
  // Values at a: where the last motion ended (read before that is replaced by b) or the last
  // band; at b: the last band. The values at b are kept as the new motion end.
  PoseValues& end = kept_values(Kept::kMotionEnd, side.reverse);
  PoseValues& band = kept_values(Kept::kBand, side.reverse);
  const bool a_at_end = end.holds(s, g, ia), a_in_band = band.holds(s, g, ia);
  const bool b_in_band = band.holds(s, g, ib);
  const std::uint32_t a_generation = end.generation;
  end.reset(s, g, ib);
  const auto& pts = s.points();
  std::vector<PendingPoint> pending;
  const float fdt = static_cast<float>(dt), fdth = static_cast<float>(dtheta);
  const int level = g.boxes.level_for(-delta);
  // Rotational travel radius of a sphere (a group or a cluster): |p| for moving samples;
  // |x - t| (+ dt along the way) for static ones. Its points travel at most fdt + rho * fdth.
  auto rho = [&](const SampleHierarchy::Sphere& sp) {
    return side.reverse ? (sp.center - origin_a).norm() + sp.radius + fdt
                        : sp.center.norm() + sp.radius;
  };
  // Every point stays within its travel of where it starts: the start sphere grown by the travel
  // holds the whole swept sphere, and a clear surface box settles it without a grid read.
  auto swept_clear = [&](const SampleHierarchy::Sphere& sp, const Eigen::Vector3f& ua, float r) {
    return g.box_clear(level, ua, sp.radius + fdt + r * fdth);
  };
  const auto& clusters = s.clusters();
  for (const auto& group : s.groups()) {
    // A group (16 clusters) away from the other part is settled by the surface boxes alone; its
    // grid bounds rarely settle a group near contact and cost more than they save (measured).
    if (swept_clear(group, ia(group.center), rho(group))) continue;
    for (int c = group.begin; c < group.end; ++c) {
      const auto& cl = clusters[c];
      const Eigen::Vector3f ua = ia(cl.center);
      const float r = rho(cl);
      if (swept_clear(cl, ua, r)) continue;
      const Eigen::Vector3f ub = ib(cl.center);
      const float lba = g.lower_bound(g.value_index(ua), ua, cl.radius);
      const float lbb = g.lower_bound(g.value_index(ub), ub, cl.radius);
      if (segment_lower(lba, lbb, g.lipschitz * (fdt + r * fdth)) > -delta) continue;
      float values_a[SampleHierarchy::kClusterSize];
      float* values_b = end.slot(c);
      const int count = cl.end - cl.begin;
      if (a_at_end && end.stamp[c] == a_generation)
        reuse(values_b, count, values_a);
      else if (a_in_band && band.has(c))
        reuse(band.slot(c), count, values_a);
      else
        cluster_values(s, cl, ua, ia, g, values_a);
      if (b_in_band && band.has(c))
        reuse(band.slot(c), count, values_b);
      else
        cluster_values(s, cl, ub, ib, g, values_b);
      end.stamp[c] = end.generation;
      for (int p = cl.begin; p < cl.end; ++p) {
        const float va = values_a[p - cl.begin], vb = values_b[p - cl.begin];
        if (!(va > -delta) || !(vb > -delta)) return false;
        const float rp = side.reverse ? (pts[p] - origin_a).norm() + fdt : pts[p].norm();
        if (segment_lower(va, vb, g.lipschitz * (fdt + rp * fdth)) > -delta) continue;
        pending.push_back({p, va, vb, rp});
      }
    }
  }
  return certify_points(side, std::move(pending), 0.0, 1.0, pose_at, dt, dtheta, delta, resolution,
                        sdf);
}

}  // namespace

bool ClearanceOracle::certify_motion(const std::function<Eigen::Isometry3d(double)>& pose_at,
                                     double dt, double dtheta, double resolution) const {
  // certify_side compares raw grid values against -delta: the offset moves that floor.
  const float delta = static_cast<float>(config_.delta - config_.offset);
  const GridContext forward(*static_sdf_, static_coarse_, static_boxes_);
  if (!certify_side({moving_, forward, false}, *static_sdf_, pose_at, dt, dtheta, delta,
                    resolution))
    return false;
  if (!has_reverse()) return true;
  const GridContext backward(*moving_sdf_, moving_coarse_, moving_boxes_);
  return certify_side({reverse_, backward, true}, *moving_sdf_, pose_at, dt, dtheta, delta,
                      resolution);
}

ClearanceOracle::ClearanceOracle(std::shared_ptr<const SdfGrid> static_sdf,
                                 const std::vector<Eigen::Vector3f>& moving_samples,
                                 OracleConfig config, std::shared_ptr<const SdfGrid> moving_sdf,
                                 const std::vector<Eigen::Vector3f>& static_samples)
    : static_sdf_(std::move(static_sdf)),
      moving_sdf_(std::move(moving_sdf)),
      moving_(moving_samples),
      reverse_(static_samples),
      config_(config) {
  if (!static_sdf_ || static_sdf_->data().empty())
    throw InputError("clearance oracle needs a built static SDF grid");
  static_coarse_ = CoarseGrid(*static_sdf_);
  static_boxes_ = SurfaceBoxes(*static_sdf_);
  if (moving_sdf_) {
    moving_coarse_ = CoarseGrid(*moving_sdf_);
    moving_boxes_ = SurfaceBoxes(*moving_sdf_);
  }
  if (moving_samples.empty()) throw InputError("clearance oracle needs moving-part samples");
  if (!(config_.delta >= 0.0) || !std::isfinite(config_.delta))
    throw InputError("delta must be a finite number >= 0, got " + std::to_string(config_.delta));
  set_offset(config_.offset);
}

void ClearanceOracle::set_offset(double offset) {
  if (!std::isfinite(offset) || std::abs(offset) >= 1.0)
    throw InputError("oracle offset must be a finite number in (-1, 1) (normalized), got " +
                     std::to_string(offset));
  config_.offset = offset;
}

double ClearanceOracle::clearance(const Eigen::Isometry3d& pose) const {
  const GridContext g(*static_sdf_, static_coarse_, static_boxes_);
  return minimum(moving_, g, IndexPose(pose, *static_sdf_)) - config_.offset;
}

double ClearanceOracle::reverse_clearance(const Eigen::Isometry3d& pose) const {
  if (!moving_sdf_ || reverse_.size() == 0) return std::numeric_limits<double>::infinity();
  const GridContext g(*moving_sdf_, moving_coarse_, moving_boxes_);
  return minimum(reverse_, g, IndexPose(pose.inverse(), *moving_sdf_)) - config_.offset;
}

double ClearanceOracle::combined_clearance(const Eigen::Isometry3d& pose) const {
  const double forward = clearance(pose);
  return has_reverse() ? std::min(forward, reverse_clearance(pose)) : forward;
}

bool ClearanceOracle::is_above_forward(const Eigen::Isometry3d& pose, double threshold) const {
  return all_above(moving_, GridContext(*static_sdf_, static_coarse_, static_boxes_),
                   IndexPose(pose, *static_sdf_), static_cast<float>(threshold + config_.offset));
}

bool ClearanceOracle::is_above(const Eigen::Isometry3d& pose, double threshold) const {
  return is_above_forward(pose, threshold) && is_above_reverse(pose, threshold);
}

bool ClearanceOracle::is_above_reverse(const Eigen::Isometry3d& pose, double threshold) const {
  if (!has_reverse()) return true;
  return all_above(reverse_, GridContext(*moving_sdf_, moving_coarse_, moving_boxes_),
                   IndexPose(pose.inverse(), *moving_sdf_),
                   static_cast<float>(threshold + config_.offset));
}

namespace {

// Calls emit(p, d, y, gradient) for every sample p of `s` whose grid value d at y = to_grid * p
// lies in (lo, hi): clusters the grid's bounds exclude are skipped, then vectorized values pick
// the candidates and the scalar value-and-gradient (the one whose value decides membership)
// runs only for points near the band. The two evaluations of the same trilinear interpolant
// differ by float rounding only (~1e-6), far inside the margin.
template <class Emit>
void for_each_in_band(const SampleHierarchy& s, const GridContext& g, const IndexPose& index_pose,
                      const Eigen::Isometry3d& to_grid, float lo, float hi, bool reverse,
                      Emit&& emit) {
  PoseValues& kept = kept_values(Kept::kBand, reverse);
  kept.reset(s, g, index_pose);
  const Eigen::Matrix3f rot = to_grid.rotation().cast<float>();
  const Eigen::Vector3f trans = to_grid.translation().cast<float>();
  const auto& points = s.points();
  const int level = g.boxes.level_for(hi);
  for (const auto& cl : s.clusters()) {
    const Eigen::Vector3f u = index_pose(cl.center);
    if (g.box_clear(level, u, cl.radius)) continue;  // every value > a level >= hi
    const float center = g.value_index(u);
    const float reach = center - g.lower_bound(center, u, cl.radius);
    if (center - reach >= hi || center + reach <= lo) continue;  // nothing in the band inside
    const int c = static_cast<int>(&cl - s.clusters().data());
    float* values = kept.slot(c);
    cluster_values(s, cl, u, index_pose, g, values);
    kept.stamp[c] = kept.generation;
    constexpr float kMargin = 1e-4f;
    for (int p = cl.begin; p < cl.end; ++p) {
      const float v = values[p - cl.begin];
      if (v <= lo - kMargin || v >= hi + kMargin) continue;
      const Eigen::Vector3f y = rot * points[p] + trans;
      Eigen::Vector3f gradient;
      const float d = g.lookup.value_and_gradient(y, gradient);
      if (d > lo && d < hi) emit(p, d, y, gradient);
    }
  }
}

// The oracle-frame pose of chart point q given in a world rotated by `frame`: frame^T T(q).
Eigen::Isometry3d oracle_frame_pose(const Config& q, const Eigen::Matrix3d& frame) {
  Eigen::Isometry3d iso = config_to_isometry(q);
  iso.linear() = frame.transpose() * iso.linear();
  iso.translation() = frame.transpose() * iso.translation();
  return iso;
}

}  // namespace

std::size_t ClearanceOracle::samples_in_band(const Config& q, std::vector<Contact>& out, double low,
                                             double high, const Eigen::Matrix3d& frame) const {
  out.clear();
  const Eigen::Isometry3d iso = oracle_frame_pose(q, frame);
  const Eigen::Matrix3f frame_f = frame.cast<float>();
  const auto derivs = rpy_rotation_derivatives(q[3], q[4], q[5]);
  const auto& points = moving_.points();
  const float offset = static_cast<float>(config_.offset);
  for_each_in_band(moving_, GridContext(*static_sdf_, static_coarse_, static_boxes_),
                   IndexPose(iso, *static_sdf_), iso, static_cast<float>(low + offset),
                   static_cast<float>(high + offset), false,
                   [&](int p, float d, const Eigen::Vector3f& x, const Eigen::Vector3f& g) {
                     Contact c;
                     c.sample = p;
                     c.distance = d - offset;
                     c.point = frame_f * x;
                     c.normal = frame_f * g;
                     const Eigen::Vector3d n = frame * g.cast<double>();
                     const Eigen::Vector3d local = points[p].cast<double>();
                     c.row.head<3>() = n;
                     for (int a = 0; a < 3; ++a) c.row[3 + a] = n.dot(derivs[a] * local);
                     out.push_back(c);
                   });
  return out.size();
}

std::size_t ClearanceOracle::append_reverse_in_band(const Config& q, std::vector<Contact>& out,
                                                    double low, double high,
                                                    const Eigen::Matrix3d& frame) const {
  if (!has_reverse()) return 0;
  const std::size_t first = out.size();
  // Static samples x map to y = inverse * x in the moving part's grid.
  const Eigen::Isometry3d inv = oracle_frame_pose(q, frame).inverse();
  // In the (rotated) chart: y = R^T (x - t), so d(d)/dt = -R g and d(d)/da = (dR/da g).(x - t).
  const Eigen::Matrix3d r = config_to_isometry(q).linear();
  const Eigen::Vector3d t = q.head<3>();
  const auto derivs = rpy_rotation_derivatives(q[3], q[4], q[5]);
  const auto& points = reverse_.points();
  const float offset = static_cast<float>(config_.offset);
  for_each_in_band(reverse_, GridContext(*moving_sdf_, moving_coarse_, moving_boxes_),
                   IndexPose(inv, *moving_sdf_), inv, static_cast<float>(low + offset),
                   static_cast<float>(high + offset), true,
                   [&](int p, float d, const Eigen::Vector3f&, const Eigen::Vector3f& g) {
                     const Eigen::Vector3d gd = g.cast<double>();
                     const Eigen::Vector3d x =
                         frame * points[p].cast<double>();  // in the rotated world
                     Contact c;
                     c.sample = p;
                     c.reverse = true;
                     c.distance = d - offset;
                     c.point = x.cast<float>();
                     c.row.head<3>() = -(r * gd);
                     for (int a = 0; a < 3; ++a) c.row[3 + a] = (derivs[a] * gd).dot(x - t);
                     c.normal = c.row.head<3>().cast<float>();
                     out.push_back(c);
                   });
  return out.size() - first;
}

}  // namespace cmg
