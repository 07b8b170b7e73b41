#include "planner/clearance_oracle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "models/error.h"
#include "planner/grid_lookup.h"

namespace cmg {

OracleCounters& oracle_counters() {
  thread_local OracleCounters counters;
  return counters;
}

namespace {

// Spreads the low 10 bits of v so that two zero bits separate each (for 30-bit Morton codes).
std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

SampleHierarchy::Sphere bounding_sphere(const Eigen::Vector3f* begin, const Eigen::Vector3f* end) {
  Eigen::AlignedBox3f box;
  for (auto* p = begin; p != end; ++p) box.extend(*p);
  SampleHierarchy::Sphere s{box.center(), 0.0f, 0, 0};
  for (auto* p = begin; p != end; ++p) s.radius = std::max(s.radius, (*p - s.center).norm());
  s.radius *= 1.0f + 1e-6f;  // float rounding must not make the sphere exclude a point
  return s;
}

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
  float h, max_u, max_v, max_w;
  float lipschitz;      // interpolant Lipschitz bound (with float slack)
  float two_eps;        // 2 x guaranteed |G - d|
  GridLookup lookup;
  const CoarseGrid& coarse;
  float coarse_slack;   // fine |G - d| bound + coarse error
  float coarse_max_u, coarse_max_v, coarse_max_w;  // fine index-space extent covered
  GridContext(const SdfGrid& g, const CoarseGrid& c)
      : data(g.data().data()),
        nx(g.dims()[0]),
        ny(g.dims()[1]),
        nz(g.dims()[2]),
        sy(g.dims()[0]),
        sz(g.dims()[0] * g.dims()[1]),
        h(static_cast<float>(g.spacing())),
        max_u(static_cast<float>(nx - 1)),
        max_v(static_cast<float>(ny - 1)),
        max_w(static_cast<float>(nz - 1)),
        lipschitz(static_cast<float>(g.lipschitz()) * 1.0001f),
        two_eps(static_cast<float>(2.0 * std::sqrt(3.0) * g.spacing()) + 2e-6f),
        lookup(g),
        coarse(c),
        coarse_slack(0.5f * two_eps + c.error),
        coarse_max_u(static_cast<float>(CoarseGrid::kFactor * (c.nx - 1))),
        coarse_max_v(static_cast<float>(CoarseGrid::kFactor * (c.ny - 1))),
        coarse_max_w(static_cast<float>(CoarseGrid::kFactor * (c.nz - 1))) {}

  // Lower bound of G over a sphere from the coarse grid alone, or -inf when the centre is outside
  // the coarse box: G(x) >= d(x) - eps >= d(c) - r - eps >= Gc(c) - r - eps - eps_c.
  float coarse_lower_bound(const Eigen::Vector3f& u, float r) const {
    return coarse_value(u) - r - coarse_slack;  // NaN outside: every comparison is false
  }
  float coarse_value(const Eigen::Vector3f& u) const {
    if (!(u.x() >= 0.0f && u.y() >= 0.0f && u.z() >= 0.0f && u.x() <= coarse_max_u &&
          u.y() <= coarse_max_v && u.z() <= coarse_max_w))
      return std::numeric_limits<float>::quiet_NaN();
    ++oracle_counters().sphere_tests;
    constexpr float kInv = 1.0f / CoarseGrid::kFactor;
    const float cu = u.x() * kInv, cv = u.y() * kInv, cw = u.z() * kInv;
    const int i = std::min(static_cast<int>(cu), coarse.nx - 2);
    const int j = std::min(static_cast<int>(cv), coarse.ny - 2);
    const int k = std::min(static_cast<int>(cw), coarse.nz - 2);
    const float fu = cu - i, fv = cv - j, fw = cw - k;
    const std::size_t sy = coarse.nx, sz = static_cast<std::size_t>(coarse.nx) * coarse.ny;
    return trilinear_cell(coarse.data.data() + (k * sz + j * sy + i), sy, sz, fu, fv, fw);
  }
  // Bounds of G over a sphere with the coarse value read once: `upper` from the coarse grid
  // (NaN outside its box); `lower` from the coarse grid, refined by the fine grid only when the
  // coarse bound leaves `threshold` undecided and the sphere is not wholly below it.
  struct SphereBounds {
    float lower, upper;
  };
  SphereBounds sphere_bounds(const Eigen::Vector3f& u, float r, float threshold) const {
    const float c = coarse_value(u);
    SphereBounds b{c - r - coarse_slack, c + r + coarse_slack};
    if (b.upper <= threshold || b.lower > threshold) return b;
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
    const float* p = data + (static_cast<std::size_t>(k) * sz + static_cast<std::size_t>(j) * sy + i);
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
    return center_value - (inside ? std::min(lipschitz * r, r + two_eps) : std::max(lipschitz, 1.0f) * r);
  }
};

// Values of one cluster's kClusterSize consecutive SoA points (outside the box: clamped value +
// distance to the box, as GridLookup). Written so the compiler vectorizes the transform, clamp,
// index and interpolation steps; the 8 corner loads stay scalar (faster than gathers here).
__attribute__((target_clones("avx2", "default"))) void cluster_values_kernel(
    const float* __restrict xs, const float* __restrict ys, const float* __restrict zs,
    const IndexPose& pose, const GridContext& g, float* __restrict out) {
  constexpr int n = SampleHierarchy::kClusterSize;
  float fu[n], fv[n], fw[n], extra[n];
  int base[n];
  const float a00 = pose.a(0, 0), a01 = pose.a(0, 1), a02 = pose.a(0, 2), b0 = pose.b.x();
  const float a10 = pose.a(1, 0), a11 = pose.a(1, 1), a12 = pose.a(1, 2), b1 = pose.b.y();
  const float a20 = pose.a(2, 0), a21 = pose.a(2, 1), a22 = pose.a(2, 2), b2 = pose.b.z();
  const int lim_i = g.nx - 2, lim_j = g.ny - 2, lim_k = g.nz - 2;
  const float mu = g.max_u, mv = g.max_v, mw = g.max_w, h = g.h;
  for (int p = 0; p < n; ++p) {
    const float u = a00 * xs[p] + a01 * ys[p] + a02 * zs[p] + b0;
    const float v = a10 * xs[p] + a11 * ys[p] + a12 * zs[p] + b1;
    const float w = a20 * xs[p] + a21 * ys[p] + a22 * zs[p] + b2;
    const float cu = std::min(std::max(u, 0.0f), mu);
    const float cv = std::min(std::max(v, 0.0f), mv);
    const float cw = std::min(std::max(w, 0.0f), mw);
    extra[p] = h * std::sqrt((u - cu) * (u - cu) + (v - cv) * (v - cv) + (w - cw) * (w - cw));
    const int i = std::min(static_cast<int>(cu), lim_i);
    const int j = std::min(static_cast<int>(cv), lim_j);
    const int k = std::min(static_cast<int>(cw), lim_k);
    fu[p] = cu - static_cast<float>(i);
    fv[p] = cv - static_cast<float>(j);
    fw[p] = cw - static_cast<float>(k);
    base[p] = k * g.sz + j * g.sy + i;
  }
  const float* d = g.data;
  const int sy = g.sy, sz = g.sz;
  float c000[n], c100[n], c010[n], c110[n], c001[n], c101[n], c011[n], c111[n];
  for (int p = 0; p < n; ++p) {
    const float* c = d + base[p];
    c000[p] = c[0];
    c100[p] = c[1];
    c010[p] = c[sy];
    c110[p] = c[sy + 1];
    c001[p] = c[sz];
    c101[p] = c[sz + 1];
    c011[p] = c[sz + sy];
    c111[p] = c[sz + sy + 1];
  }
  for (int p = 0; p < n; ++p) {
    const float c00 = c000[p] + fu[p] * (c100[p] - c000[p]);
    const float c10 = c010[p] + fu[p] * (c110[p] - c010[p]);
    const float c01 = c001[p] + fu[p] * (c101[p] - c001[p]);
    const float c11 = c011[p] + fu[p] * (c111[p] - c011[p]);
    const float c0 = c00 + fv[p] * (c10 - c00), c1 = c01 + fv[p] * (c11 - c01);
    out[p] = c0 + fw[p] * (c1 - c0) + extra[p];
  }
}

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

// True iff every sample's value exceeds `threshold`, descending the sphere hierarchy; the most
// penetrated groups are visited first so invalid configurations exit early.
bool all_above(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose,
               float threshold) {
  ++oracle_counters().queries;
  if (s.size() == 0) return true;
  const auto& root = s.root();
  const Eigen::Vector3f ru = pose(root.center);
  if (g.sphere_bounds(ru, root.radius, threshold).lower > threshold) return true;
  const auto& groups = s.groups();
  const auto& clusters = s.clusters();
  constexpr int kStack = 256;
  std::pair<float, int> stack_order[kStack];
  thread_local std::vector<std::pair<float, int>> heap_order;
  std::pair<float, int>* order = stack_order;
  if (groups.size() > kStack) {
    if (heap_order.size() < groups.size()) heap_order.resize(groups.size());
    order = heap_order.data();
  }
  int open = 0;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Eigen::Vector3f u = pose(groups[gi].center);
    const auto b = g.sphere_bounds(u, groups[gi].radius, threshold);
    if (b.upper <= threshold) return false;  // wholly below: decides at once (deep overlaps)
    if (b.lower > threshold) continue;
    order[open++] = {b.lower, static_cast<int>(gi)};
  }
  std::sort(order, order + open);
  float values[SampleHierarchy::kClusterSize];
  for (int o = 0; o < open; ++o) {
    const auto& group = groups[order[o].second];
    for (int c = group.begin; c < group.end; ++c) {
      const auto& cl = clusters[c];
      const Eigen::Vector3f u = pose(cl.center);
      const auto b = g.sphere_bounds(u, cl.radius, threshold);
      if (b.upper <= threshold) return false;
      if (b.lower > threshold) continue;
      cluster_values(s, cl, u, pose, g, values);
      for (int p = 0; p < cl.end - cl.begin; ++p)
        if (!(values[p] > threshold)) return false;
    }
  }
  return true;
}

// Exact minimum of the sample values, skipping clusters whose lower bound cannot beat it.
float minimum(const SampleHierarchy& s, const GridContext& g, const IndexPose& pose) {
  ++oracle_counters().queries;
  if (s.size() == 0) return std::numeric_limits<float>::infinity();
  const auto& groups = s.groups();
  const auto& clusters = s.clusters();
  constexpr int kStack = 256;
  float stack_lb[kStack];
  thread_local std::vector<float> heap_lb;
  float* lb = stack_lb;
  if (groups.size() > kStack) {
    if (heap_lb.size() < groups.size()) heap_lb.resize(groups.size());
    lb = heap_lb.data();
  }
  std::size_t first = 0;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const Eigen::Vector3f u = pose(groups[gi].center);
    lb[gi] = g.lower_bound(g.value_index(u), u, groups[gi].radius);
    lb[gi] = std::max(lb[gi], g.coarse_lower_bound(u, groups[gi].radius));
    if (lb[gi] < lb[first]) first = gi;
  }
  float best = std::numeric_limits<float>::infinity();
  float values[SampleHierarchy::kClusterSize];
  auto scan_group = [&](std::size_t gi) {
    for (int c = groups[gi].begin; c < groups[gi].end; ++c) {
      const auto& cl = clusters[c];
      const Eigen::Vector3f u = pose(cl.center);
      if (g.coarse_lower_bound(u, cl.radius) >= best) continue;
      if (g.lower_bound(g.value_index(u), u, cl.radius) >= best) continue;
      cluster_values(s, cl, u, pose, g, values);
      for (int p = 0; p < cl.end - cl.begin; ++p) best = std::min(best, values[p]);
    }
  };
  scan_group(first);  // the most promising group first gives a tight bound early
  for (std::size_t gi = 0; gi < groups.size(); ++gi)
    if (gi != first && lb[gi] < best) scan_group(gi);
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
      if (std::min(p.v0, p.v1) - 0.5f * lipschitz * travel > -delta) continue;
      open.push_back(p);
      rho_max = std::max(rho_max, p.rho);
    }
    if (open.empty()) return true;
    if (scale * (dt + rho_max * dtheta) < resolution) return false;
    const double tm = 0.5 * (t0 + t1);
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

bool certify_side(const MotionSide& side, const SdfGrid& sdf,
                  const std::function<Eigen::Isometry3d(double)>& pose_at, double dt,
                  double dtheta, float delta, double resolution) {
  const SampleHierarchy& s = side.samples;
  const GridContext& g = side.grid;
  ++oracle_counters().queries;
  Eigen::Isometry3d a = pose_at(0.0), b = pose_at(1.0);
  const Eigen::Vector3f origin_a = a.translation().cast<float>();  // moving origin, world
  if (side.reverse) {
    a = a.inverse();
    b = b.inverse();
  }
  const IndexPose ia(a, sdf), ib(b, sdf);
  const auto& pts = s.points();
  std::vector<PendingPoint> pending;
  const float fdt = static_cast<float>(dt), fdth = static_cast<float>(dtheta);
  for (const auto& cl : s.clusters()) {
    const Eigen::Vector3f ua = ia(cl.center), ub = ib(cl.center);
    const float lba = g.lower_bound(g.value_index(ua), ua, cl.radius);
    const float lbb = g.lower_bound(g.value_index(ub), ub, cl.radius);
    // Rotational travel radius: |p| for moving samples; |x - t| (+ dt along the way) for static.
    const float rho = side.reverse ? (cl.center - origin_a).norm() + cl.radius + fdt
                                   : cl.center.norm() + cl.radius;
    if (std::min(lba, lbb) - 0.5f * g.lipschitz * (fdt + rho * fdth) > -delta) continue;
    float values_a[SampleHierarchy::kClusterSize], values_b[SampleHierarchy::kClusterSize];
    cluster_values(s, cl, ua, ia, g, values_a);
    cluster_values(s, cl, ub, ib, g, values_b);
    for (int p = cl.begin; p < cl.end; ++p) {
      const float va = values_a[p - cl.begin], vb = values_b[p - cl.begin];
      if (!(va > -delta) || !(vb > -delta)) return false;
      const float rp = side.reverse ? (pts[p] - origin_a).norm() + fdt : pts[p].norm();
      if (std::min(va, vb) - 0.5f * g.lipschitz * (fdt + rp * fdth) > -delta) continue;
      pending.push_back({p, va, vb, rp});
    }
  }
  return certify_points(side, std::move(pending), 0.0, 1.0, pose_at, dt, dtheta, delta,
                        resolution, sdf);
}

}  // namespace

bool ClearanceOracle::certify_motion(const std::function<Eigen::Isometry3d(double)>& pose_at,
                                     double dt, double dtheta, double resolution) const {
  const float delta = static_cast<float>(config_.delta);
  const GridContext forward(*static_sdf_, static_coarse_);
  if (!certify_side({moving_, forward, false}, *static_sdf_, pose_at, dt, dtheta, delta, resolution))
    return false;
  if (!has_reverse()) return true;
  const GridContext backward(*moving_sdf_, moving_coarse_);
  return certify_side({reverse_, backward, true}, *moving_sdf_, pose_at, dt, dtheta, delta,
                      resolution);
}

CoarseGrid::CoarseGrid(const SdfGrid& fine) {
  const Eigen::Vector3i& n = fine.dims();
  nx = std::max(2, (n[0] - 1) / kFactor + 1);
  ny = std::max(2, (n[1] - 1) / kFactor + 1);
  nz = std::max(2, (n[2] - 1) / kFactor + 1);
  data.resize(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        data[(static_cast<std::size_t>(k) * ny + j) * nx + i] =
            fine.node(std::min(i * kFactor, n[0] - 1), std::min(j * kFactor, n[1] - 1),
                      std::min(k * kFactor, n[2] - 1));
  // Interpolating a 1-Lipschitz field from nodes H apart errs by <= H sqrt(3)/2; the sampled
  // fine nodes carry at most the fine grid's far-field error.
  const double big_h = kFactor * fine.spacing();
  error = static_cast<float>(0.5 * std::sqrt(3.0) * big_h + fine.far_error_bound()) + 1e-6f;
}

SampleHierarchy::SampleHierarchy(const std::vector<Eigen::Vector3f>& input) {
  if (input.empty()) return;
  Eigen::AlignedBox3f box;
  for (const auto& p : input) box.extend(p);
  const Eigen::Vector3f extent = box.sizes().cwiseMax(1e-12f);
  std::vector<std::pair<std::uint32_t, int>> keyed(input.size());
  for (std::size_t n = 0; n < input.size(); ++n) {
    const Eigen::Vector3f u = ((input[n] - box.min()).cwiseQuotient(extent) * 1023.0f);
    const auto q = [](float x) { return static_cast<std::uint32_t>(std::clamp(x, 0.0f, 1023.0f)); };
    keyed[n] = {spread_bits(q(u.x())) | (spread_bits(q(u.y())) << 1) | (spread_bits(q(u.z())) << 2),
                static_cast<int>(n)};
  }
  std::stable_sort(keyed.begin(), keyed.end());
  points_.reserve(input.size());
  for (const auto& [code, n] : keyed) points_.push_back(input[n]);

  const int n = static_cast<int>(points_.size());
  for (int b = 0; b < n; b += kClusterSize) {
    const int e = std::min(n, b + kClusterSize);
    Sphere s = bounding_sphere(points_.data() + b, points_.data() + e);
    s.begin = b;
    s.end = e;
    clusters_.push_back(s);
  }
  const int nc = static_cast<int>(clusters_.size());
  for (int b = 0; b < nc; b += kGroupSize) {
    const int e = std::min(nc, b + kGroupSize);
    const int pb = clusters_[b].begin, pe = clusters_[e - 1].end;
    Sphere s = bounding_sphere(points_.data() + pb, points_.data() + pe);
    s.begin = b;
    s.end = e;
    groups_.push_back(s);
  }
  root_ = bounding_sphere(points_.data(), points_.data() + n);
  const std::size_t padded = clusters_.size() * kClusterSize;
  xs_.resize(padded);
  ys_.resize(padded);
  zs_.resize(padded);
  for (const auto& cl : clusters_)
    for (int p = cl.begin; p < cl.begin + kClusterSize; ++p) {
      const auto& q = points_[std::min(p, cl.end - 1)];
      xs_[p] = q.x();
      ys_[p] = q.y();
      zs_[p] = q.z();
    }
  root_.begin = 0;
  root_.end = static_cast<int>(groups_.size());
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
  if (moving_sdf_) moving_coarse_ = CoarseGrid(*moving_sdf_);
  if (moving_samples.empty()) throw InputError("clearance oracle needs moving-part samples");
  if (!(config_.delta >= 0.0) || !std::isfinite(config_.delta))
    throw InputError("delta must be a finite number >= 0, got " + std::to_string(config_.delta));
}

double ClearanceOracle::clearance(const Eigen::Isometry3d& pose) const {
  const GridContext g(*static_sdf_, static_coarse_);
  return minimum(moving_, g, IndexPose(pose, *static_sdf_));
}

double ClearanceOracle::reverse_clearance(const Eigen::Isometry3d& pose) const {
  if (!moving_sdf_ || reverse_.size() == 0) return std::numeric_limits<double>::infinity();
  const GridContext g(*moving_sdf_, moving_coarse_);
  return minimum(reverse_, g, IndexPose(pose.inverse(), *moving_sdf_));
}

double ClearanceOracle::combined_clearance(const Eigen::Isometry3d& pose) const {
  const double forward = clearance(pose);
  return has_reverse() ? std::min(forward, reverse_clearance(pose)) : forward;
}

bool ClearanceOracle::is_above_forward(const Eigen::Isometry3d& pose, double threshold) const {
  return all_above(moving_, GridContext(*static_sdf_, static_coarse_), IndexPose(pose, *static_sdf_),
                   static_cast<float>(threshold));
}

bool ClearanceOracle::is_above(const Eigen::Isometry3d& pose, double threshold) const {
  const float t = static_cast<float>(threshold);
  if (!all_above(moving_, GridContext(*static_sdf_, static_coarse_), IndexPose(pose, *static_sdf_), t))
    return false;
  if (!has_reverse()) return true;
  return all_above(reverse_, GridContext(*moving_sdf_, moving_coarse_), IndexPose(pose.inverse(), *moving_sdf_), t);
}

bool ClearanceOracle::is_above_reverse(const Eigen::Isometry3d& pose, double threshold) const {
  if (!has_reverse()) return true;
  return all_above(reverse_, GridContext(*moving_sdf_, moving_coarse_),
                   IndexPose(pose.inverse(), *moving_sdf_), static_cast<float>(threshold));
}

std::size_t ClearanceOracle::samples_in_band(const Config& q, std::vector<Contact>& out,
                                             double low, double high,
                                             const Eigen::Matrix3d& frame) const {
  out.clear();
  Eigen::Isometry3d iso = config_to_isometry(q);
  iso.linear() = frame.transpose() * iso.linear();
  iso.translation() = frame.transpose() * iso.translation();
  const Eigen::Matrix3f frame_f = frame.cast<float>();
  const IndexPose index_pose(iso, *static_sdf_);
  const GridContext g(*static_sdf_, static_coarse_);
  const GridLookup& grid = g.lookup;
  const Eigen::Matrix3f rot = iso.rotation().cast<float>();
  const Eigen::Vector3f trans = iso.translation().cast<float>();
  const float lo = static_cast<float>(low), hi = static_cast<float>(high);
  const auto derivs = rpy_rotation_derivatives(q[3], q[4], q[5]);
  const auto& points = moving_.points();
  for (const auto& cl : moving_.clusters()) {
    const Eigen::Vector3f u = index_pose(cl.center);
    const float center = g.value_index(u);
    const float reach = center - g.lower_bound(center, u, cl.radius);
    if (center - reach >= hi || center + reach <= lo) continue;  // nothing in the band inside
    for (int p = cl.begin; p < cl.end; ++p) {
      const Eigen::Vector3f x = rot * points[p] + trans;
      Eigen::Vector3f g;
      const float d = grid.value_and_gradient(x, g);
      if (!(d > lo && d < hi)) continue;
      Contact c;
      c.sample = p;
      c.distance = d;
      c.point = frame_f * x;
      c.normal = frame_f * g;
      const Eigen::Vector3d n = frame * g.cast<double>();
      const Eigen::Vector3d local = points[p].cast<double>();
      c.row.head<3>() = n;
      for (int a = 0; a < 3; ++a) c.row[3 + a] = n.dot(derivs[a] * local);
      out.push_back(c);
    }
  }
  return out.size();
}

}  // namespace cmg
