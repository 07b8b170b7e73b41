// SdfGrid::build: exact distance band, ray-parity sign vote, exact EDT far field (docs/sdf.md).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include "models/error.h"
#include "models/stop_flag.h"
#include "models/winding_number.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/geometry/sdf_internal.h"

namespace cmg {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kHalfDiag = 0.8660254037844386;  // sqrt(3)/2

// Build-time geometry in double. pos() is the same expression as SdfGrid::node_position(), so
// the sign pass and the distance pass agree bit for bit on where a node is.
struct Geometry {
  Eigen::Vector3d origin;
  double h = 0.0;
  int n[3] = {0, 0, 0};
  double pos(int axis, int i) const { return origin[axis] + h * i; }
  std::size_t idx(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * n[1] + j) * n[0] + i;
  }
  std::size_t count() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
  // Nodes whose coordinate along `axis` may lie in [lo, hi] (widened by one: callers test exactly).
  void range(int axis, double lo, double hi, int& i0, int& i1) const {
    i0 = std::max(0, static_cast<int>(std::floor((lo - origin[axis]) / h)));
    i1 = std::min(n[axis] - 1, static_cast<int>(std::ceil((hi - origin[axis]) / h)));
  }
};

// Slabs of node layers along `axis`; each holds the triangles whose [lo-expand, hi+expand] range
// along `axis` meets it. One thread owns a slab, so writes need no atomics.
struct Slabs {
  std::vector<int> begin;  // node layer range [begin[s], begin[s+1])
  std::vector<std::vector<int>> tris;
};

Slabs make_slabs(const Mesh& mesh, const Geometry& g, int axis, double expand, int threads) {
  Slabs s;
  const int layers = g.n[axis];
  const int count = std::clamp(4 * threads, 1, layers);
  for (int i = 0; i <= count; ++i)
    s.begin.push_back(static_cast<int>(static_cast<long long>(layers) * i / count));
  s.tris.resize(count);
  std::vector<int> slab_of(layers);
  for (int i = 0; i < count; ++i)
    for (int l = s.begin[i]; l < s.begin[i + 1]; ++l) slab_of[l] = i;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    double lo = mesh.vertices[tri[0]][axis], hi = lo;
    for (int c = 1; c < 3; ++c) {
      lo = std::min(lo, mesh.vertices[tri[c]][axis]);
      hi = std::max(hi, mesh.vertices[tri[c]][axis]);
    }
    int l0, l1;
    g.range(axis, lo - expand, hi + expand, l0, l1);
    if (l0 > l1) continue;
    for (int i = slab_of[l0]; i <= slab_of[l1]; ++i) s.tris[i].push_back(t);
  }
  return s;
}

// Triangle with the products Ericson's closest-point test needs, so a node costs two dots.
struct Tri {
  Eigen::Vector3d a, ab, ac, normal;  // normal: unit, zero when degenerate
  double abab, abac, acac;
  Eigen::Vector3d b, c;
};

Tri prepare(const Mesh& mesh, const Eigen::Vector3i& t) {
  Tri r;
  r.a = mesh.vertices[t[0]];
  r.b = mesh.vertices[t[1]];
  r.c = mesh.vertices[t[2]];
  r.ab = r.b - r.a;
  r.ac = r.c - r.a;
  r.abab = r.ab.dot(r.ab);
  r.abac = r.ab.dot(r.ac);
  r.acac = r.ac.dot(r.ac);
  const Eigen::Vector3d n = r.ab.cross(r.ac);
  const double len = n.norm();
  r.normal = len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  return r;
}

// Ericson's region test (Real-Time Collision Detection 5.1.5) with the dots of b-p and c-p derived
// from those of a-p; returns the distance.
inline double tri_distance(const Tri& t, const Eigen::Vector3d& ap) {
  const double d1 = t.ab.dot(ap), d2 = t.ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return ap.norm();
  const double d3 = d1 - t.abab, d4 = d2 - t.abac;
  if (d3 >= 0.0 && d4 <= d3) return (ap - t.ab).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return (ap - (d1 / (d1 - d3)) * t.ab).norm();
  const double d5 = d1 - t.abac, d6 = d2 - t.acac;
  if (d6 >= 0.0 && d5 <= d6) return (ap - t.ac).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return (ap - (d2 / (d2 - d6)) * t.ac).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (ap - t.ab - w * (t.ac - t.ab)).norm();
  }
  return std::abs(t.normal.dot(ap));
}

// Every pass polls `stop` (Ctrl-C) at least once per node layer or row of its work and skips the
// rest once it is set (an OpenMP loop cannot break); build() then throws Interrupted, so a
// partial grid never leaves it.
void throw_if_stopped(const std::atomic<bool>* stop) {
  if (stop_requested(stop)) throw Interrupted("interrupted while building an SDF grid");
}

// Pass 1: dist[n] = min over triangles whose w-expanded bbox holds n of the exact distance, kept
// only where it is <= w (elsewhere +inf or an upper bound of the true distance).
void exact_band(const Mesh& mesh, const Geometry& g, double w, int threads,
                std::vector<float>& dist, const std::atomic<bool>* stop) {
  const Slabs slabs = make_slabs(mesh, g, 2, w, threads);
  const int count = static_cast<int>(slabs.tris.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int s = 0; s < count; ++s) {
    for (const int ti : slabs.tris[s]) {
      if (stop_requested(stop)) break;
      const Eigen::Vector3i& tri = mesh.triangles[ti];
      const Tri t = prepare(mesh, tri);
      const bool degenerate = t.normal.squaredNorm() == 0.0;
      const Eigen::Vector3d lo = t.a.cwiseMin(t.b).cwiseMin(t.c);
      const Eigen::Vector3d hi = t.a.cwiseMax(t.b).cwiseMax(t.c);
      int r0[3], r1[3];
      for (int a = 0; a < 3; ++a) g.range(a, lo[a] - w, hi[a] + w, r0[a], r1[a]);
      r0[2] = std::max(r0[2], slabs.begin[s]);
      r1[2] = std::min(r1[2], slabs.begin[s + 1] - 1);
      for (int k = r0[2]; k <= r1[2] && !stop_requested(stop); ++k) {
        for (int j = r0[1]; j <= r1[1]; ++j) {
          float* row = dist.data() + g.idx(0, j, k);
          Eigen::Vector3d ap(0.0, g.pos(1, j) - t.a.y(), g.pos(2, k) - t.a.z());
          for (int i = r0[0]; i <= r1[0]; ++i) {
            ap.x() = g.pos(0, i) - t.a.x();
            // The plane distance is a lower bound: skip nodes that cannot improve or enter the
            // band.
            const double limit = std::min(static_cast<double>(row[i]), w);
            double d;
            if (degenerate) {
              d = point_triangle_distance(ap + t.a, t.a, t.b, t.c);
            } else {
              if (std::abs(t.normal.dot(ap)) > limit) continue;
              d = tri_distance(t, ap);
            }
            row[i] = std::min(row[i], static_cast<float>(d));
          }
        }
      }
    }
  }
}

// 2D orientation of p against the directed line a->b.
inline double orient(double as, double at, double bs, double bt, double ps, double pt) {
  return (bs - as) * (pt - at) - (bt - at) * (ps - as);
}

// Pass 2, one ray axis: toggles bit (1 << axis) at the first node after every crossing, so that a
// prefix XOR along the ray gives the parity of crossings before each node.
void toggle_crossings(const Mesh& mesh, const Geometry& g, int axis, int threads,
                      std::vector<std::uint8_t>& bits, const std::atomic<bool>* stop) {
  const int oa = axis == 0 ? 1 : 0;  // 2D coordinates (s, t) = (coord oa, coord pa)
  const int pa = axis == 2 ? 1 : 2;  // slabs along pa
  const Slabs slabs = make_slabs(mesh, g, pa, 0.0, threads);
  const int count = static_cast<int>(slabs.tris.size());
  const std::uint8_t bit = static_cast<std::uint8_t>(1u << axis);
  int step[3];
  step[0] = 1;
  step[1] = g.n[0];
  step[2] = g.n[0] * g.n[1];
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int s = 0; s < count; ++s) {
    for (const int ti : slabs.tris[s]) {
      if (stop_requested(stop)) break;
      const Eigen::Vector3i& tri = mesh.triangles[ti];
      double ps[3], pt[3], px[3];
      for (int c = 0; c < 3; ++c) {
        const Eigen::Vector3d& v = mesh.vertices[tri[c]];
        ps[c] = v[oa];
        pt[c] = v[pa];
        px[c] = v[axis];
      }
      if (orient(ps[0], pt[0], ps[1], pt[1], ps[2], pt[2]) == 0.0) continue;  // edge-on
      int s0, s1, t0, t1;
      g.range(oa, std::min({ps[0], ps[1], ps[2]}), std::max({ps[0], ps[1], ps[2]}), s0, s1);
      g.range(pa, std::min({pt[0], pt[1], pt[2]}), std::max({pt[0], pt[1], pt[2]}), t0, t1);
      t0 = std::max(t0, slabs.begin[s]);
      t1 = std::min(t1, slabs.begin[s + 1] - 1);
      for (int kt = t0; kt <= t1 && !stop_requested(stop); ++kt) {
        const double qt = g.pos(pa, kt);
        for (int js = s0; js <= s1; ++js) {
          const double qs = g.pos(oa, js);
          // Edge e runs from corner e to corner e+1. Evaluated with the smaller vertex index first
          // so both triangles of a shared edge get bit-identical (negated) values.
          double e[3];
          bool pos = false, neg = false;
          for (int c = 0; c < 3; ++c) {
            const int a = c, b = (c + 1) % 3;
            e[c] = tri[a] < tri[b] ? orient(ps[a], pt[a], ps[b], pt[b], qs, qt)
                                   : -orient(ps[b], pt[b], ps[a], pt[a], qs, qt);
            pos |= e[c] > 0.0;
            neg |= e[c] < 0.0;
          }
          if (pos == neg) continue;  // outside (mixed signs) or all zero
          // On an edge: the CCW-directed edge owns the point iff it points "down" or "right"
          // (antisymmetric, so exactly one of two opposite triangles counts it).
          bool owned = true;
          for (int c = 0; c < 3 && owned; ++c) {
            if (e[c] != 0.0) continue;
            const int a = pos ? c : (c + 1) % 3, b = pos ? (c + 1) % 3 : c;
            const double ds = ps[b] - ps[a], dt = pt[b] - pt[a];
            owned = dt < 0.0 || (dt == 0.0 && ds > 0.0);
          }
          if (!owned) continue;
          const double x = (e[1] * px[0] + e[2] * px[1] + e[0] * px[2]) / (e[0] + e[1] + e[2]);
          // First node strictly after the crossing.
          int i = static_cast<int>(std::floor((x - g.origin[axis]) / g.h)) + 1;
          i = std::clamp(i, 0, g.n[axis]);
          while (i > 0 && g.pos(axis, i - 1) > x) --i;
          while (i < g.n[axis] && g.pos(axis, i) <= x) ++i;
          if (i == g.n[axis]) continue;
          int node[3];
          node[axis] = i;
          node[oa] = js;
          node[pa] = kt;
          bits[static_cast<std::size_t>(node[2]) * step[2] +
               static_cast<std::size_t>(node[1]) * step[1] + node[0]] ^= bit;
        }
      }
    }
  }
}

// Pass 2: inside iff at least two of the three axis parities say so. Returns disagreements.
std::size_t sign_vote(const Mesh& mesh, const Geometry& g, int threads,
                      std::vector<std::uint8_t>& bits, const std::atomic<bool>* stop) {
  for (int axis = 0; axis < 3; ++axis) {
    toggle_crossings(mesh, g, axis, threads, bits, stop);
    throw_if_stopped(stop);
  }
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int k = 0; k < nz; ++k) {
    if (stop_requested(stop)) continue;
    std::uint8_t* p = bits.data() + k * plane;
    for (int j = 0; j < ny; ++j) {
      std::uint8_t* row = p + static_cast<std::size_t>(j) * nx;
      std::uint8_t acc = 0;
      for (int i = 0; i < nx; ++i) {
        acc ^= row[i] & 1u;
        row[i] = static_cast<std::uint8_t>((row[i] & ~1u) | acc);
      }
      if (j > 0)
        for (int i = 0; i < nx; ++i) row[i] ^= row[i - nx] & 2u;
    }
  }
  throw_if_stopped(stop);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int j = 0; j < ny; ++j) {
    if (stop_requested(stop)) continue;
    for (int k = 1; k < nz; ++k) {
      std::uint8_t* row = bits.data() + k * plane + static_cast<std::size_t>(j) * nx;
      // The row one plane below, as a pointer: row[i - plane] converted i - plane to an unsigned
      // offset that wraps (UBSan: pointer overflow), though the element is in the array.
      const std::uint8_t* below = row - plane;
      for (int i = 0; i < nx; ++i) row[i] ^= below[i] & 4u;
    }
  }
  throw_if_stopped(stop);
  std::size_t disagreements = 0;
#pragma omp parallel for schedule(static) reduction(+ : disagreements) num_threads(threads)
  for (int k = 0; k < nz; ++k) {
    if (stop_requested(stop)) continue;
    std::uint8_t* p = bits.data() + k * plane;
    for (std::size_t i = 0; i < plane; ++i) {
      const unsigned v = p[i] & 7u;
      disagreements += (v != 0u && v != 7u);
      p[i] = static_cast<std::uint8_t>(((v & 1u) + ((v >> 1) & 1u) + (v >> 2)) >= 2u);
    }
  }
  throw_if_stopped(stop);
  return disagreements;
}

// Pass 2 for meshes that are not one closed surface: inside iff the generalized winding number at
// the node is >= 1/2. Band nodes are evaluated exactly. Along a row, a run of non-band nodes
// never crosses the surface (consecutive nodes are h apart, both more than w >= h from it), and
// there |grad w| <= L / (4 pi d^2) (L the boundary length, d the distance to the boundary), so a
// node inherits the sign of the run's last exact node while that bound cannot carry w across
// 1/2; otherwise it is evaluated exactly. Rows in parallel; the result does not depend on the
// thread count.
std::size_t winding_sign(const Mesh& mesh, const Geometry& g, const std::vector<float>& dist,
                         float band, int threads, std::vector<std::uint8_t>& inside,
                         const std::atomic<bool>* stop) {
  const WindingNumberTree winding(mesh);
  const double rate = winding.boundary_length() / (4.0 * 3.14159265358979323846);
  const int rows = g.n[1] * g.n[2];
  std::size_t evaluated = 0;
#pragma omp parallel for schedule(dynamic, 16) reduction(+ : evaluated) num_threads(threads)
  for (int r = 0; r < rows; ++r) {
    if (stop_requested(stop)) continue;
    const int j = r % g.n[1], k = r / g.n[1];
    const std::size_t base = g.idx(0, j, k);
    bool anchored = false;
    double w_anchor = 0.0, d_anchor = 0.0, travelled = 0.0;
    for (int i = 0; i < g.n[0]; ++i) {
      const Eigen::Vector3d p(g.pos(0, i), g.pos(1, j), g.pos(2, k));
      const bool in_band = dist[base + i] <= band;
      if (anchored && !in_band) {
        travelled += g.h;
        const double d = d_anchor - travelled;
        if (rate == 0.0 || (d > 0.0 && std::abs(w_anchor - 0.5) > rate * travelled / (d * d))) {
          inside[base + i] = w_anchor >= 0.5;
          continue;
        }
      }
      if (stop_requested(stop)) break;  // an exact evaluation can be slow on a large mesh
      const double w = winding(p);
      ++evaluated;
      inside[base + i] = w >= 0.5;
      anchored = !in_band;
      if (anchored) {
        w_anchor = w;
        d_anchor = rate == 0.0 ? 0.0 : winding.boundary_distance(p);
        travelled = 0.0;
      }
    }
  }
  throw_if_stopped(stop);
  return evaluated;
}

// Pass 3: sq[n] = squared distance (in voxels^2) from n to the nearest band node.
void distance_transform(const Geometry& g, int threads, std::vector<float>& sq,
                        const std::atomic<bool>* stop) {
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
  const int longest = std::max({nx, ny, nz});
#pragma omp parallel num_threads(threads)
  {
    std::vector<float> line(longest);
    std::vector<int> v(longest);
    std::vector<float> root(longest);
    std::vector<double> z(longest + 1);
#pragma omp for schedule(static)
    for (int k = 0; k < nz; ++k) {
      if (stop_requested(stop)) continue;
      for (int j = 0; j < ny; ++j)
        sdf_detail::edt_line(sq.data() + k * plane + j * nx, nx, v.data(), root.data(), z.data());
      for (int i = 0; i < nx; ++i) {
        float* base = sq.data() + k * plane + i;
        for (int j = 0; j < ny; ++j) line[j] = base[static_cast<std::size_t>(j) * nx];
        sdf_detail::edt_line(line.data(), ny, v.data(), root.data(), z.data());
        for (int j = 0; j < ny; ++j) base[static_cast<std::size_t>(j) * nx] = line[j];
      }
    }
#pragma omp for schedule(static)
    for (int j = 0; j < ny; ++j) {
      if (stop_requested(stop)) continue;
      for (int i = 0; i < nx; ++i) {
        float* base = sq.data() + static_cast<std::size_t>(j) * nx + i;
        for (int k = 0; k < nz; ++k) line[k] = base[k * plane];
        sdf_detail::edt_line(line.data(), nz, v.data(), root.data(), z.data());
        for (int k = 0; k < nz; ++k) base[k * plane] = line[k];
      }
    }
  }
  throw_if_stopped(stop);
}

std::string describe(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace

namespace sdf_detail {

void edt_line(float* f, int n, int* v, float* root, double* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    const double fq = f[q] + static_cast<double>(q) * q;
    double s = -std::numeric_limits<double>::infinity();
    while (k >= 0) {
      const int r = v[k];
      s = (fq - (root[k] + static_cast<double>(r) * r)) / (2.0 * (q - r));
      if (s > z[k]) break;
      --k;  // z[0] = -inf, so this stops at k = 0
    }
    ++k;
    v[k] = q;
    root[k] = f[q];
    z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) return;  // no finite sample on this line: stays +inf
  int e = 0;
  for (int q = 0; q < n; ++q) {
    while (z[e + 1] < q) ++e;
    const double d = static_cast<double>(q - v[e]);
    f[q] = static_cast<float>(d * d + root[e]);
  }
}

void validate(const Mesh& mesh, const SdfGridConfig& config) {
  if (config.resolution < 8 || config.resolution > 1024)
    throw InputError("sdf resolution must be in [8, 1024], got " +
                     std::to_string(config.resolution));
  // Padding is in normalized units (the assembled pair has radius 1); 1e308 crashed the build
  // (SIGSEGV).
  if (!(config.padding >= 0.0 && config.padding <= 10.0))
    throw InputError("sdf padding must be in [0, 10] (normalized), got " +
                     describe(config.padding));
  if (config.band_voxels < 1 || config.band_voxels > 1024)
    throw InputError("sdf band_voxels must be in [1, 1024], got " +
                     std::to_string(config.band_voxels));
  if (config.threads < 0)
    throw InputError("sdf threads must be >= 0, got " + std::to_string(config.threads));
  if (mesh.triangles.empty()) throw InputError("sdf: mesh has no triangles");
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.triangles[t][c];
      if (v < 0 || v >= nv)
        throw InputError("sdf: triangle " + std::to_string(t) + " uses vertex " +
                         std::to_string(v) + " of " + std::to_string(nv));
      if (!mesh.vertices[v].allFinite())
        throw InputError("sdf: vertex " + std::to_string(v) + " is not finite");
    }
}

}  // namespace sdf_detail

SdfGrid SdfGrid::build(const Mesh& mesh, const SdfGridConfig& config, SdfBuildStats* stats,
                       const std::atomic<bool>* stop) {
  const auto start = Clock::now();
  sdf_detail::validate(mesh, config);
  const int threads = config.threads > 0 ? config.threads : omp_get_max_threads();

  // Grid over the padded bounding box of the used vertices; the float origin is the real one.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) {
      lo = lo.cwiseMin(mesh.vertices[t[c]]);
      hi = hi.cwiseMax(mesh.vertices[t[c]]);
    }
  lo.array() -= config.padding;
  hi.array() += config.padding;
  SdfGrid grid;
  for (int a = 0; a < 3; ++a) {
    float o = static_cast<float>(lo[a]);
    if (o > lo[a]) o = std::nextafter(o, -kInf);  // keep the box covering the mesh
    grid.origin_[a] = o;
  }
  Geometry g;
  g.origin = grid.origin_.cast<double>();
  const Eigen::Vector3d extent = hi - g.origin;
  const double longest = extent.maxCoeff();
  if (!(longest > 0.0))
    throw InputError("sdf: mesh has zero extent (all vertices coincide and padding is 0)");
  g.h = longest / (config.resolution - 1);
  for (int a = 0; a < 3; ++a) {
    g.n[a] = std::max(2, static_cast<int>(std::ceil(extent[a] / g.h - 1e-9)) + 1);
    grid.dims_[a] = g.n[a];
  }
  grid.spacing_ = g.h;
  grid.inv_spacing_ = static_cast<float>(1.0 / g.h);
  const double w = config.band_voxels * g.h;
  grid.band_ = w;
  // Rounding is monotone, so every node with true distance <= w has float distance <= float(w).
  const float wf = static_cast<float>(w);

  auto t0 = Clock::now();
  throw_if_stopped(stop);
  grid.data_.assign(g.count(), kInf);
  exact_band(mesh, g, w, threads, grid.data_, stop);
  throw_if_stopped(stop);
  const double band_seconds = since(t0);

  t0 = Clock::now();
  std::vector<std::uint8_t> inside(g.count(), 0);
  std::size_t disagreements = 0, winding_evaluations = 0;
  if (config.sign == SignMethod::winding_number)
    winding_evaluations = winding_sign(mesh, g, grid.data_, wf, threads, inside, stop);
  else
    disagreements = sign_vote(mesh, g, threads, inside, stop);
  const double sign_seconds = since(t0);

  t0 = Clock::now();
  std::vector<float> sq(g.count());
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const std::size_t plane = static_cast<std::size_t>(nx) * ny;
  std::size_t band_nodes = 0;
  // Node planes (k) as the unit of work, so each one polls `stop`.
#pragma omp parallel for schedule(static) reduction(+ : band_nodes) num_threads(threads)
  for (int k = 0; k < nz; ++k) {
    if (stop_requested(stop)) continue;
    for (std::size_t i = k * plane; i < (k + 1) * plane; ++i) {
      const bool in_band = grid.data_[i] <= wf;
      sq[i] = in_band ? 0.0f : kInf;
      band_nodes += in_band;
    }
  }
  throw_if_stopped(stop);
  distance_transform(g, threads, sq, stop);
  // Far value e + w - h*sqrt(3)/2 is within h*sqrt(3)/2 of the truth; an exact distance to some
  // triangle (an upper bound) that is smaller is at least as close.
  const double offset = w - kHalfDiag * g.h;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int k = 0; k < nz; ++k) {
    if (stop_requested(stop)) continue;
    for (std::size_t i = k * plane; i < (k + 1) * plane; ++i) {
      float d = grid.data_[i];
      if (!(d <= wf)) d = std::min(d, static_cast<float>(std::sqrt(double(sq[i])) * g.h + offset));
      grid.data_[i] = inside[i] ? -d : d;
    }
  }
  throw_if_stopped(stop);
  const double far_seconds = since(t0);

  // Gradient bound of the trilinear interpolant: each partial derivative is a convex combination
  // of axis differences / h. At least 1 so it also covers the distance-to-box term outside.
  float max_diff = 0.0f;
  const float* v = grid.data_.data();
#pragma omp parallel for schedule(static) reduction(max : max_diff) num_threads(threads)
  for (int k = 0; k < nz; ++k) {
    if (stop_requested(stop)) continue;
    for (int j = 0; j < ny; ++j) {
      const std::size_t r = k * plane + static_cast<std::size_t>(j) * nx;
      for (int i = 0; i < nx; ++i) {
        const float c = v[r + i];
        if (i + 1 < nx) max_diff = std::max(max_diff, std::abs(v[r + i + 1] - c));
        if (j + 1 < ny) max_diff = std::max(max_diff, std::abs(v[r + i + nx] - c));
        if (k + 1 < nz) max_diff = std::max(max_diff, std::abs(v[r + i + plane] - c));
      }
    }
  }
  throw_if_stopped(stop);
  grid.lipschitz_ = 1.7320508075688772 * std::max(1.0, double(max_diff) / g.h);

  if (stats) {
    *stats = SdfBuildStats{};
    stats->seconds = since(start);
    stats->band_seconds = band_seconds;
    stats->sign_seconds = sign_seconds;
    stats->far_seconds = far_seconds;
    stats->band_nodes = band_nodes;
    stats->sign_disagreements = disagreements;
    stats->sign = config.sign;
    stats->winding_evaluations = winding_evaluations;
  }
  return grid;
}

}  // namespace cmg
