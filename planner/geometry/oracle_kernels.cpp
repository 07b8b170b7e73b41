// The clearance oracle's data structures (sample hierarchy, coarse grid, surface boxes) and its
// vectorized per-cluster kernel; the queries are in clearance_oracle.cpp.
#include <omp.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

#include "planner/geometry/oracle_kernels.h"
#include "planner/geometry/sdf_internal.h"

namespace cmg {

namespace {

// Splits [begin, end) along its bounding box's longest axis at a multiple of `leaf` points
// (about the middle), recursively, until every part holds at most `leaf` points. Consecutive
// runs of `leaf` points are then compact: on the datasets' parts their spheres have about half
// the radius of runs of the same length along a Morton curve (cluster radius 0.05 vs 0.09-0.11).
void median_split(Eigen::Vector3f* begin, Eigen::Vector3f* end, std::ptrdiff_t leaf) {
  const std::ptrdiff_t n = end - begin;
  if (n <= leaf) return;
  Eigen::AlignedBox3f box;
  for (auto* p = begin; p != end; ++p) box.extend(*p);
  int axis = 0;
  box.sizes().maxCoeff(&axis);
  Eigen::Vector3f* mid = begin + leaf * (((n + leaf - 1) / leaf) / 2);
  std::nth_element(begin, mid, end, [axis](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return a[axis] < b[axis];
  });
  median_split(begin, mid, leaf);
  median_split(mid, end, leaf);
}

SampleHierarchy::Sphere bounding_sphere(const Eigen::Vector3f* begin, const Eigen::Vector3f* end) {
  Eigen::AlignedBox3f box;
  for (auto* p = begin; p != end; ++p) box.extend(*p);
  SampleHierarchy::Sphere s{box.center(), 0.0f, 0, 0};
  for (auto* p = begin; p != end; ++p) s.radius = std::max(s.radius, (*p - s.center).norm());
  s.radius *= 1.0f + 1e-6f;  // float rounding must not make the sphere exclude a point
  return s;
}

}  // namespace

namespace oracle_detail {

// Written so the compiler vectorizes the transform, clamp, index and interpolation steps; the 8
// corner loads stay scalar (faster than gathers here). The distance to the box (points outside
// the grid) is a separate pass taken only when some point is outside, so the main loop carries
// no sqrt (whose errno semantics keep GCC from vectorizing it).
__attribute__((target_clones("avx2", "default"))) void cluster_values_kernel(
    const float* __restrict xs, const float* __restrict ys, const float* __restrict zs,
    const IndexPose& pose, const GridContext& g, float* __restrict out) {
  constexpr int n = SampleHierarchy::kClusterSize;
  float fu[n], fv[n], fw[n], sq[n];
  int base[n];
  const float a00 = pose.a(0, 0), a01 = pose.a(0, 1), a02 = pose.a(0, 2), b0 = pose.b.x();
  const float a10 = pose.a(1, 0), a11 = pose.a(1, 1), a12 = pose.a(1, 2), b1 = pose.b.y();
  const float a20 = pose.a(2, 0), a21 = pose.a(2, 1), a22 = pose.a(2, 2), b2 = pose.b.z();
  const int lim_i = g.nx - 2, lim_j = g.ny - 2, lim_k = g.nz - 2;
  const float mu = g.max_u, mv = g.max_v, mw = g.max_w;
  const int sy = g.sy, sz = g.sz;
  int outside = 0;
  for (int p = 0; p < n; ++p) {
    const float u = a00 * xs[p] + a01 * ys[p] + a02 * zs[p] + b0;
    const float v = a10 * xs[p] + a11 * ys[p] + a12 * zs[p] + b1;
    const float w = a20 * xs[p] + a21 * ys[p] + a22 * zs[p] + b2;
    const float cu = std::min(std::max(u, 0.0f), mu);
    const float cv = std::min(std::max(v, 0.0f), mv);
    const float cw = std::min(std::max(w, 0.0f), mw);
    const float s = (u - cu) * (u - cu) + (v - cv) * (v - cv) + (w - cw) * (w - cw);
    sq[p] = s;
    outside |= static_cast<int>(s > 0.0f);
    const int i = std::min(static_cast<int>(cu), lim_i);
    const int j = std::min(static_cast<int>(cv), lim_j);
    const int k = std::min(static_cast<int>(cw), lim_k);
    fu[p] = cu - static_cast<float>(i);
    fv[p] = cv - static_cast<float>(j);
    fw[p] = cw - static_cast<float>(k);
    base[p] = k * sz + j * sy + i;
  }
  const float* d = g.data;
  // The cells of uniform (cold) queries miss the cache: ask for all of them before the loads.
  for (int p = 0; p < n; ++p) {
    __builtin_prefetch(d + base[p]);
    __builtin_prefetch(d + base[p] + sy);
    __builtin_prefetch(d + base[p] + sz);
    __builtin_prefetch(d + base[p] + sz + sy);
  }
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
    out[p] = c0 + fw[p] * (c1 - c0);
  }
  if (outside)
    for (int p = 0; p < n; ++p) out[p] += g.h * std::sqrt(sq[p]);
}

}  // namespace oracle_detail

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
  // Per coarse cell, the largest |fine node - coarse interpolant| over its (kFactor + 1)^3 fine
  // nodes (those that exist), in double.
  const std::size_t sy = nx, sz = static_cast<std::size_t>(nx) * ny;
  const int cx = nx - 1, cy = ny - 1, cz = nz - 1;
  std::vector<double> cell_max(static_cast<std::size_t>(cx) * cy * cz, 0.0);
  double dev = 0.0;
#pragma omp parallel for schedule(static) reduction(max : dev)
  for (int ck = 0; ck < cz; ++ck)
    for (int cj = 0; cj < cy; ++cj)
      for (int ci = 0; ci < cx; ++ci) {
        double m = 0.0;
        const float* cell = data.data() + (ck * sz + cj * sy + ci);
        for (int c = 0; c <= kFactor; ++c)
          for (int b = 0; b <= kFactor; ++b)
            for (int a = 0; a <= kFactor; ++a) {
              const int i = kFactor * ci + a, j = kFactor * cj + b, k = kFactor * ck + c;
              if (i >= n[0] || j >= n[1] || k >= n[2]) continue;
              const float g = trilinear_cell(cell, sy, sz, a * (1.0f / kFactor),
                                             b * (1.0f / kFactor), c * (1.0f / kFactor));
              m = std::max(m, std::abs(double(fine.node(i, j, k)) - double(g)));
            }
        cell_max[(static_cast<std::size_t>(ck) * cy + cj) * cx + ci] = m;
        dev = std::max(dev, m);
      }
  deviation_unit = static_cast<float>(dev / 255.0 * (1.0 + 1e-6)) + 1e-9f;
  cell_deviation.resize(cell_max.size());
  for (std::size_t c = 0; c < cell_max.size(); ++c)
    cell_deviation[c] =
        static_cast<std::uint8_t>(std::min(255.0, std::ceil(cell_max[c] / deviation_unit)));
}

SampleHierarchy::SampleHierarchy(const std::vector<Eigen::Vector3f>& input) {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id++;
  if (input.empty()) return;
  // Groups are runs of kGroupSize clusters and clusters runs of kClusterSize points: split for
  // groups first, then inside each group for its clusters.
  points_ = input;
  constexpr std::ptrdiff_t kGroupPoints = std::ptrdiff_t{kClusterSize} * kGroupSize;
  Eigen::Vector3f* all = points_.data();
  median_split(all, all + points_.size(), kGroupPoints);
  for (std::size_t b = 0; b < points_.size(); b += kGroupPoints)
    median_split(all + b, all + std::min(points_.size(), b + kGroupPoints), kClusterSize);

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
  // Principal axes of the points; the extents are the exact projections (plus float slack), so
  // the box contains every point whatever the axes' quality.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& q : points_) mean += q.cast<double>();
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& q : points_) {
    const Eigen::Vector3d d = q.cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Matrix3d axes = eig.eigenvectors();
  if (eig.info() != Eigen::Success || !axes.allFinite()) axes.setIdentity();
  axes.col(2) = axes.col(0).cross(axes.col(1)).normalized();  // exactly orthonormal, right-handed
  axes.col(1) = axes.col(2).cross(axes.col(0)).normalized();
  axes.col(0).normalize();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& q : points_) {
    const Eigen::Vector3d t = axes.transpose() * q.cast<double>();
    lo = lo.cwiseMin(t);
    hi = hi.cwiseMax(t);
  }
  box_.axes = axes.cast<float>();
  box_.center = (axes * (0.5 * (lo + hi))).cast<float>();
  box_.half = (0.5 * (hi - lo) * (1.0 + 1e-6)).cast<float>() + Eigen::Vector3f::Constant(1e-6f);
}

namespace {

// Per brick (kBrick^3 cells), the smallest value among the corners of its cells. Parallel over
// brick layers along z: each layer's nodes are read by its own thread, which writes only there.
std::vector<float> brick_minima(const SdfGrid& grid, const Eigen::Vector3i& cells,
                                const Eigen::Vector3i& bricks) {
  constexpr int kB = SurfaceBoxes::kBrick;
  const Eigen::Vector3i& n = grid.dims();
  const std::size_t bplane = static_cast<std::size_t>(bricks.x()) * bricks.y();
  std::vector<float> out(bplane * bricks.z(), std::numeric_limits<float>::infinity());
  const float* v = grid.data().data();
  // Node i is a corner of cells i - 1 and i (those that exist): bricks [first, last].
  auto first = [](int i) { return std::max(i - 1, 0) / kB; };
  auto last = [&](int i, int a) { return std::min(i, cells[a] - 1) / kB; };
#pragma omp parallel for schedule(dynamic)
  for (int bz = 0; bz < bricks.z(); ++bz) {
    float* layer = out.data() + bz * bplane;
    const int k_end = std::min(kB * (bz + 1), n.z() - 1);
    for (int k = kB * bz; k <= k_end; ++k)
      for (int j = 0; j < n.y(); ++j) {
        const float* row = v + (static_cast<std::size_t>(k) * n.y() + j) * n.x();
        const int by0 = first(j), by1 = last(j, 1);
        for (int i = 0; i < n.x(); ++i) {
          const int bx0 = first(i), bx1 = last(i, 0);
          for (int by = by0; by <= by1; ++by)
            for (int bx = bx0; bx <= bx1; ++bx) {
              float& m = layer[static_cast<std::size_t>(by) * bricks.x() + bx];
              m = std::min(m, row[i]);
            }
        }
      }
  }
  return out;
}

// SurfaceBoxes::reach: floor of the distance from every kReachStep-th node to the nearest cell
// with a corner value <= tau_0 + slack. The closest point of a unit cell to an integer point is
// one of its corners, so that is the distance to the nearest node of such a cell (the 3^3
// dilation of the low nodes): an exact separable squared distance transform, sampled per pass.
std::vector<std::uint8_t> reach_field(const SdfGrid& grid, float level,
                                      const Eigen::Vector3i& lat) {
  constexpr int kStep = SurfaceBoxes::kReachStep;
  const int nx = grid.dims()[0], ny = grid.dims()[1], nz = grid.dims()[2];
  const std::size_t plane = static_cast<std::size_t>(nx) * ny, total = plane * nz;
  const float* v = grid.data().data();
  std::vector<std::uint8_t> mark(total), tmp(total);
  // mark = low nodes, then dilated along x, y and z (tmp and mark alternate).
#pragma omp parallel for schedule(static)
  for (std::size_t n = 0; n < total; ++n) mark[n] = v[n] <= level ? 1 : 0;
  const std::size_t strides[3] = {1, static_cast<std::size_t>(nx), plane};
  const int dims[3] = {nx, ny, nz};
  for (int a = 0; a < 3; ++a) {
    const std::size_t st = strides[a], outer = total / (st * dims[a]);
#pragma omp parallel for schedule(static) collapse(2)
    for (std::size_t o = 0; o < outer; ++o)
      for (int i = 0; i < dims[a]; ++i) {
        const std::size_t base = (o * dims[a] + i) * st;
        const std::uint8_t* m = mark.data() + base;
        std::uint8_t* t = tmp.data() + base;
        const std::ptrdiff_t lo = i > 0 ? -static_cast<std::ptrdiff_t>(st) : 0;
        const std::ptrdiff_t hi = i + 1 < dims[a] ? static_cast<std::ptrdiff_t>(st) : 0;
        if (st == 1) {
          t[0] = m[0] | m[lo] | m[hi];
          continue;
        }
        // Neighbours as pointers: m[n + lo] turned the negative lo into a wrapping unsigned
        // offset (UBSan: pointer overflow), though the element is in the array.
        const std::uint8_t *below = m + lo, *above = m + hi;
        for (std::size_t n = 0; n < st; ++n) t[n] = m[n] | below[n] | above[n];
      }
    mark.swap(tmp);
  }
  const float inf = std::numeric_limits<float>::infinity();
  // Pass x: squared distance along the row, at lattice columns only.
  std::vector<float> fx(static_cast<std::size_t>(lat.x()) * ny * nz);
#pragma omp parallel
  {
    std::vector<int> before(nx);
#pragma omp for schedule(static)
    for (int row = 0; row < ny * nz; ++row) {
      const std::uint8_t* m = mark.data() + static_cast<std::size_t>(row) * nx;
      float* out = fx.data() + static_cast<std::size_t>(row) * lat.x();
      int last = -1;  // nearest marked node at or before i, then at or after i
      for (int i = 0; i < nx; ++i) before[i] = last = m[i] ? i : last;
      last = -1;
      for (int i = nx - 1; i >= 0; --i) {
        last = m[i] ? i : last;
        if (i % kStep != 0) continue;
        float d = inf;
        if (before[i] >= 0) d = static_cast<float>(i - before[i]);
        if (last >= 0) d = std::min(d, static_cast<float>(last - i));
        out[i / kStep] = d * d;
      }
    }
  }
  // Passes y and z: lower envelopes of parabolas along the column, sampled at lattice rows.
  auto pass = [&](const std::vector<float>& in, int n, std::size_t stride, int lines,
                  std::size_t line_step, std::vector<float>& out, int kept,
                  std::size_t out_stride) {
#pragma omp parallel
    {
      std::vector<float> line(n), root(n);
      std::vector<int> vv(n);
      std::vector<double> z(n + 1);
#pragma omp for schedule(static)
      for (int l = 0; l < lines; ++l) {
        const std::size_t base = (l / line_step) * stride * n + l % line_step;
        for (int q = 0; q < n; ++q) line[q] = in[base + q * stride];
        sdf_detail::edt_line(line.data(), n, vv.data(), root.data(), z.data());
        const std::size_t obase = (l / line_step) * out_stride * kept + l % line_step;
        for (int b = 0; b < kept; ++b) out[obase + b * out_stride] = line[b * kStep];
      }
    }
  };
  std::vector<float> fy(static_cast<std::size_t>(lat.x()) * lat.y() * nz);
  pass(fx, ny, lat.x(), lat.x() * nz, lat.x(), fy, lat.y(), lat.x());
  std::vector<float> fz(static_cast<std::size_t>(lat.x()) * lat.y() * lat.z());
  const std::size_t lplane = static_cast<std::size_t>(lat.x()) * lat.y();
  pass(fy, nz, lplane, static_cast<int>(lplane), lplane, fz, lat.z(), lplane);
  std::vector<std::uint8_t> reach(fz.size());
  for (std::size_t n = 0; n < fz.size(); ++n)  // floor of an exact distance: a lower bound
    reach[n] = static_cast<std::uint8_t>(std::min(255.0, std::floor(std::sqrt(double(fz[n])))));
  return reach;
}

}  // namespace

SurfaceBoxes::SurfaceBoxes(const SdfGrid& grid) {
  if (grid.data().empty()) return;
  const Eigen::Vector3i& n = grid.dims();
  const float h = static_cast<float>(grid.spacing());
  // Levels 0, h, 2h, 4h, ..., 2^14 h (beyond the values of any padded grid of the datasets).
  constexpr int kLevels = 16;
  levels.push_back(0.0f);
  for (int k = 1; k < kLevels; ++k) levels.push_back(h * std::ldexp(1.0f, k - 1));
  // Float slack: a trilinear blend of corners > tau + slack is > tau despite rounding (values
  // are at most a few units, whose ulp is ~5e-7).
  constexpr float kSlack = 1e-5f;
  const int nx = n[0], ny = n[1], nz = n[2];
  const int big = std::numeric_limits<int>::max();
  // Per level l: index range of the nodes with levels[l-1] + slack < value <= levels[l] + slack;
  // the prefix union below makes box l cover every node <= levels[l] + slack.
  std::vector<Eigen::Vector3i> nlo(kLevels, Eigen::Vector3i::Constant(big));
  std::vector<Eigen::Vector3i> nhi(kLevels, Eigen::Vector3i::Constant(-1));
  const float* v = grid.data().data();
#pragma omp parallel
  {
    std::vector<Eigen::Vector3i> tlo(kLevels, Eigen::Vector3i::Constant(big));
    std::vector<Eigen::Vector3i> thi(kLevels, Eigen::Vector3i::Constant(-1));
#pragma omp for schedule(static)
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j) {
        const float* row = v + (static_cast<std::size_t>(k) * ny + j) * nx;
        for (int i = 0; i < nx; ++i) {
          const float x = row[i];
          if (!(x <= levels.back() + kSlack)) continue;  // also skips NaN
          int l = 0;
          if (x > kSlack) {
            int e = 0;
            std::frexp(x / h, &e);  // x / h < 2^e, so levels[e + 1] >= x
            l = std::clamp(e + 1, 1, kLevels - 1);
            while (l > 0 && levels[l - 1] + kSlack >= x) --l;
            while (levels[l] + kSlack < x) ++l;
          }
          const Eigen::Vector3i idx(i, j, k);
          tlo[l] = tlo[l].cwiseMin(idx);
          thi[l] = thi[l].cwiseMax(idx);
        }
      }
#pragma omp critical
    for (int l = 0; l < kLevels; ++l) {
      nlo[l] = nlo[l].cwiseMin(tlo[l]);
      nhi[l] = nhi[l].cwiseMax(thi[l]);
    }
  }
  const float inf = std::numeric_limits<float>::infinity();
  for (int l = 0; l < kLevels; ++l) {
    if (l > 0) {
      nlo[l] = nlo[l].cwiseMin(nlo[l - 1]);
      nhi[l] = nhi[l].cwiseMax(nhi[l - 1]);
    }
    Eigen::Vector3f a = Eigen::Vector3f::Constant(inf), b = Eigen::Vector3f::Constant(-inf);
    if (nhi[l].x() >= 0)
      for (int ax = 0; ax < 3; ++ax) {
        // The cells with such a node as a corner span [node - 1, node + 1]; a face on the grid's
        // boundary extends to infinity (outside points read their clamped point).
        a[ax] = nlo[l][ax] - 1 <= 0 ? -inf : static_cast<float>(nlo[l][ax] - 1);
        b[ax] = nhi[l][ax] + 1 >= n[ax] - 1 ? inf : static_cast<float>(nhi[l][ax] + 1);
      }
    lo.push_back(a);
    hi.push_back(b);
  }
  // Bricks: occupancy per level as 3-D prefix sums over (bricks + 1)^3 entries.
  cells = n - Eigen::Vector3i::Ones();
  for (int a = 0; a < 3; ++a) bricks[a] = (cells[a] + kBrick - 1) / kBrick;
  const std::vector<float> minima = brick_minima(grid, cells, bricks);
  const int px = bricks.x() + 1, py = bricks.y() + 1, pz = bricks.z() + 1;
  for (int l = 0; l < kBrickLevels && l < kLevels; ++l) {
    std::vector<std::uint32_t> p(static_cast<std::size_t>(px) * py * pz, 0);
    auto at = [&](int x, int y, int z) -> std::uint32_t& {
      return p[(static_cast<std::size_t>(z) * py + y) * px + x];
    };
    for (int z = 1; z < pz; ++z)
      for (int y = 1; y < py; ++y)
        for (int x = 1; x < px; ++x) {
          const float m =
              minima[(static_cast<std::size_t>(z - 1) * bricks.y() + (y - 1)) * bricks.x() + x - 1];
          const std::uint32_t occupied = m <= levels[l] + kSlack ? 1u : 0u;
          at(x, y, z) = occupied + at(x - 1, y, z) + at(x, y - 1, z) + at(x, y, z - 1) -
                        at(x - 1, y - 1, z) - at(x - 1, y, z - 1) - at(x, y - 1, z - 1) +
                        at(x - 1, y - 1, z - 1);
        }
    prefix.push_back(std::move(p));
  }
  for (int a = 0; a < 3; ++a) lattice[a] = cells[a] / kReachStep + 1;
  reach = reach_field(grid, levels[0] + kSlack, lattice);
}

}  // namespace cmg
