#pragma once
// Internals of the clearance oracle shared by its translation units (clearance_oracle.cpp,
// oracle_kernels.cpp): per-query grid context with the rigorous sphere bounds, and the
// vectorized per-cluster value kernel. Not public API.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/grid_lookup.h"

namespace cmg::oracle_detail {

// A pose folded into the grid's index space: u = A p + b with A = R / h, b = (t - origin) / h.
struct IndexPose {
  Eigen::Matrix3f a;
  Eigen::Vector3f b;
  IndexPose(const Eigen::Isometry3d& pose, const SdfGrid& grid) {
    const double inv_h = 1.0 / grid.spacing();
    a = (pose.rotation() * inv_h).cast<float>();
    b = ((pose.translation() - grid.origin().cast<double>()) * inv_h).cast<float>();
  }
  Eigen::Vector3f operator()(const Eigen::Vector3f& p) const { return a * p + b; }
};

// Everything the skip tests and kernels need about one grid, precomputed per query.
struct GridContext {
  const float* data;
  int nx, ny, nz;
  int sy, sz;
  float h, inv_h, max_u, max_v, max_w;
  float lipschitz;  // interpolant Lipschitz bound (with float slack)
  float two_eps;    // 2 x guaranteed |G - d|
  GridLookup lookup;
  const CoarseGrid& coarse;
  const SurfaceBoxes& boxes;
  float coarse_slack;                              // fine |G - d| bound + coarse error
  float coarse_max_u, coarse_max_v, coarse_max_w;  // fine index-space extent covered
  GridContext(const SdfGrid& g, const CoarseGrid& c, const SurfaceBoxes& b)
      : data(g.data().data()),
        nx(g.dims()[0]),
        ny(g.dims()[1]),
        nz(g.dims()[2]),
        sy(g.dims()[0]),
        sz(g.dims()[0] * g.dims()[1]),
        h(static_cast<float>(g.spacing())),
        inv_h(static_cast<float>(1.0 / g.spacing())),
        max_u(static_cast<float>(nx - 1)),
        max_v(static_cast<float>(ny - 1)),
        max_w(static_cast<float>(nz - 1)),
        lipschitz(static_cast<float>(g.lipschitz()) * 1.0001f),
        two_eps(static_cast<float>(2.0 * std::sqrt(3.0) * g.spacing()) + 2e-6f),
        lookup(g),
        coarse(c),
        boxes(b),
        coarse_slack(0.5f * two_eps + c.error),
        coarse_max_u(static_cast<float>(CoarseGrid::kFactor * (c.nx - 1))),
        coarse_max_v(static_cast<float>(CoarseGrid::kFactor * (c.ny - 1))),
        coarse_max_w(static_cast<float>(CoarseGrid::kFactor * (c.nz - 1))) {}

  // Surface box tests (no grid read): true iff the sphere (radius in mesh units) misses box k
  // (aabb_clear) or touches none of its occupied bricks (bricks_clear), so all its values exceed
  // boxes.levels[k]. k == levels.size() means "no usable level".
  bool aabb_clear(int k, const Eigen::Vector3f& u, float r) const {
    if (k >= static_cast<int>(boxes.levels.size())) return false;
    ++oracle_counters().box_tests;
    return boxes.misses(k, u, r * inv_h);
  }
  bool bricks_clear(int k, const Eigen::Vector3f& u, float r) const {
    if (k >= static_cast<int>(boxes.prefix.size())) return false;
    ++oracle_counters().box_tests;
    return boxes.misses_bricks(k, u, r * inv_h);
  }
  // Level 0 only: the reach field (one byte read) shows the sphere touches no level-0 cell.
  bool reach_clear(int k, const Eigen::Vector3f& u, float r) const {
    if (k != 0) return false;
    ++oracle_counters().box_tests;
    return boxes.misses_reach(u, r * inv_h);
  }
  // The tests without a grid read that need no more than one cache line: box, then reach.
  bool quick_clear(int k, const Eigen::Vector3f& u, float r) const {
    return aabb_clear(k, u, r) || reach_clear(k, u, r);
  }
  bool box_clear(int k, const Eigen::Vector3f& u, float r) const {
    return quick_clear(k, u, r) || bricks_clear(k, u, r);
  }
  // The oriented box of a sample set against box k (no grid read).
  bool oriented_clear(int k, const SampleHierarchy::Box& b, const IndexPose& pose) const {
    if (k >= static_cast<int>(boxes.levels.size())) return false;
    ++oracle_counters().box_tests;
    // pose.a = R / h: its columns have norm 1 / h, so h pose.a is the rotation.
    return boxes.misses_oriented(k, pose(b.center), (h * pose.a) * b.axes, b.half * inv_h);
  }
  float box_lower_bound(const Eigen::Vector3f& u, float r) const {
    ++oracle_counters().box_tests;
    const float b = boxes.lower_bound(u, r * inv_h);
    return b < boxes.levels[0] && boxes.misses_reach(u, r * inv_h) ? boxes.levels[0] : b;
  }

  // What a sphere of radius r (mesh units) can lose against its centre's value G(c), centre in
  // the grid: min(L r, r + 2 eps) (docs/oracle.md).
  float centre_loss(float r) const { return std::min(lipschitz * r, r + two_eps); }
  // Lower bound of G over a sphere from a coarse value v at its centre c (in the coarse box) and
  // the deviation bound dev of c's coarse cell: G(x) >= d(x) - eps >= d(c) - r - eps >= Gc(c) -
  // eps_c - r - eps (the old form, for cells whose deviation is large), and G(x) >= G(c) -
  // centre_loss(r) >= Gc(c) - dev - centre_loss(r).
  float coarse_sphere_lower(float v, float dev, float r) const {
    return std::max(v - r - coarse_slack, v - dev - centre_loss(r));
  }
  // Lower bound of G over a sphere from the coarse grid alone (NaN for a non-finite centre).
  // Centres outside the fine grid: G(x) = G(clamp x) + h |x - clamp x|, clamping is 1-Lipschitz
  // (clamp x lies in the sphere of radius r about f = clamp u) and the distance to the box is
  // 1-Lipschitz (h |x - clamp x| >= D - r with D = h |u - f|), so the bound over the sphere about f
  // plus max(0, D - r) holds. f outside the coarse box (a strip of < kFactor cells at the grid's
  // upper faces): d(y) >= d(c) - |y - c| with c = f clamped to the coarse box, so the sphere about
  // c grown by |f - c| is used with the old form.
  float coarse_lower_bound(const Eigen::Vector3f& u, float r) const {
    float dev;
    const float v = coarse_value(u, &dev);
    return v == v ? coarse_sphere_lower(v, dev, r) : coarse_lower_bound_outside(u, r, true);
  }
  // The same for a centre outside the coarse box. Without `deviation` the deviation bytes are
  // not read (the old form at f only): validity, whose sub-microsecond queries would pay for an
  // extra cold byte more than the tighter bound saves.
  float coarse_lower_bound_outside(const Eigen::Vector3f& u, float r, bool deviation) const {
    const Eigen::Vector3f f(std::clamp(u.x(), 0.0f, max_u), std::clamp(u.y(), 0.0f, max_v),
                            std::clamp(u.z(), 0.0f, max_w));
    const float out = std::max(0.0f, h * (u - f).norm() * (1.0f - 1e-6f) - r);
    float dev = std::numeric_limits<float>::infinity();
    const float vf = coarse_value(f, deviation ? &dev : nullptr);
    if (vf == vf) return out + coarse_sphere_lower(vf, dev, r);
    const Eigen::Vector3f c(std::min(f.x(), coarse_max_u), std::min(f.y(), coarse_max_v),
                            std::min(f.z(), coarse_max_w));
    return out + coarse_value(c) - (r + h * (f - c).norm() * (1.0f + 1e-6f)) - coarse_slack;
  }
  bool in_coarse_box(const Eigen::Vector3f& u) const {
    return u.x() >= 0.0f && u.y() >= 0.0f && u.z() >= 0.0f && u.x() <= coarse_max_u &&
           u.y() <= coarse_max_v && u.z() <= coarse_max_w;
  }
  // Coarse interpolant Gc at u, NaN outside the coarse box; with `dev`, also the deviation
  // bound of u's coarse cell (|G - Gc| <= *dev on that cell).
  float coarse_value(const Eigen::Vector3f& u, float* dev = nullptr) const {
    if (!in_coarse_box(u)) return std::numeric_limits<float>::quiet_NaN();
    ++oracle_counters().sphere_tests;
    constexpr float kInv = 1.0f / CoarseGrid::kFactor;
    const float cu = u.x() * kInv, cv = u.y() * kInv, cw = u.z() * kInv;
    const int i = std::min(static_cast<int>(cu), coarse.nx - 2);
    const int j = std::min(static_cast<int>(cv), coarse.ny - 2);
    const int k = std::min(static_cast<int>(cw), coarse.nz - 2);
    const float fu = cu - i, fv = cv - j, fw = cw - k;
    const std::size_t sy = coarse.nx, sz = static_cast<std::size_t>(coarse.nx) * coarse.ny;
    if (dev) *dev = coarse.deviation_at(i, j, k);
    return trilinear_cell(coarse.data.data() + (k * sz + j * sy + i), sy, sz, fu, fv, fw);
  }
  // Bounds of G over a sphere with the coarse value read once: `upper` from the coarse grid
  // (NaN outside its box); `lower` from the coarse grid, then (when that leaves `threshold`
  // undecided and the sphere is not wholly below it) from the bricks of `level` (the level for
  // the threshold: clear gives lower = +inf) and last from the fine grid.
  struct SphereBounds {
    float lower, upper;
  };
  SphereBounds sphere_bounds(const Eigen::Vector3f& u, float r, float threshold, int level) const {
    const float c = coarse_value(u);
    SphereBounds b{c - r - coarse_slack, c + r + coarse_slack};
    if (b.upper <= threshold || b.lower > threshold) return b;
    if (bricks_clear(level, u, r)) return {std::numeric_limits<float>::infinity(), b.upper};
    const float f = lower_bound(value_index(u), u, r);
    b.lower = b.lower > f ? b.lower : f;  // NaN (outside the coarse box) yields f
    return b;
  }

  // Value at an index-space point (outside: clamped value + distance to the box).
  float value_index(const Eigen::Vector3f& u) const {
    const Eigen::Vector3f c(std::clamp(u.x(), 0.0f, max_u), std::clamp(u.y(), 0.0f, max_v),
                            std::clamp(u.z(), 0.0f, max_w));
    const float extra = h * (u - c).norm();
    const int i = std::min(static_cast<int>(c.x()), nx - 2);
    const int j = std::min(static_cast<int>(c.y()), ny - 2);
    const int k = std::min(static_cast<int>(c.z()), nz - 2);
    const float fu = c.x() - i, fv = c.y() - j, fw = c.z() - k;
    const float* p =
        data + (static_cast<std::size_t>(k) * sz + static_cast<std::size_t>(j) * sy + i);
    return trilinear_cell(p, sy, sz, fu, fv, fw) + extra;
  }
  bool sphere_inside(const Eigen::Vector3f& u, float radius_index) const {
    return u.x() - radius_index >= 0.0f && u.y() - radius_index >= 0.0f &&
           u.z() - radius_index >= 0.0f && u.x() + radius_index <= max_u &&
           u.y() + radius_index <= max_v && u.z() + radius_index <= max_w;
  }
  // Lower bound of G over a sphere (index-space centre u, radius r in mesh units) given G(u).
  float lower_bound(float center_value, const Eigen::Vector3f& u, float r) const {
    ++oracle_counters().sphere_tests;
    const bool inside = sphere_inside(u, 0.0f);
    return center_value -
           (inside ? std::min(lipschitz * r, r + two_eps) : std::max(lipschitz, 1.0f) * r);
  }
};

// Values of one cluster's kClusterSize consecutive SoA points (outside the box: clamped value +
// distance to the box, as GridLookup).
void cluster_values_kernel(const float* __restrict xs, const float* __restrict ys,
                           const float* __restrict zs, const IndexPose& pose, const GridContext& g,
                           float* __restrict out);

// Values of one cluster's points into out[0 .. cluster size). Non-finite poses go through the
// scalar path (NaN in, NaN out) rather than into integer conversions.
inline void cluster_values(const SampleHierarchy& s, const SampleHierarchy::Sphere& cl,
                           const Eigen::Vector3f& center_index, const IndexPose& pose,
                           const GridContext& g, float* out) {
  const int begin = cl.begin;
  oracle_counters().points += cl.end - cl.begin;
  if (center_index.allFinite()) {
    // Padded SoA arrays make every cluster a full kClusterSize block.
    cluster_values_kernel(s.xs() + begin, s.ys() + begin, s.zs() + begin, pose, g, out);
  } else {
    for (int p = begin; p < cl.end; ++p) out[p - begin] = std::numeric_limits<float>::quiet_NaN();
  }
}

}  // namespace cmg::oracle_detail
