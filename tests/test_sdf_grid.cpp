// SdfGrid: node accuracy against brute force, sign robustness, interpolation and gradient, the
// Lipschitz bound, outside-the-box extension (file format, cache and config checks:
// test_sdf_cache.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <tuple>

#include "planner/geometry/sdf_grid.h"

namespace cmg {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Builds meshes with exactly shared vertices (welded by exact coordinates).
struct MeshBuilder {
  Mesh mesh;
  std::map<std::tuple<double, double, double>, int> ids;
  int vertex(const Eigen::Vector3d& p) {
    auto [it, fresh] = ids.try_emplace({p.x(), p.y(), p.z()}, static_cast<int>(ids.size()));
    if (fresh) mesh.vertices.push_back(p);
    return it->second;
  }
  void tri(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    mesh.triangles.emplace_back(vertex(a), vertex(b), vertex(c));
  }
};

// Box over the coordinate lists (first and last entries are the faces), one quad per cell of
// each face split along the (i, j) -> (i + 1, j + 1) diagonal, outward CCW.
Mesh make_tensor_box(const std::vector<double> (&coords)[3]) {
  MeshBuilder b;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      auto at = [&](std::size_t i, std::size_t j) {
        Eigen::Vector3d p;
        p[axis] = side ? coords[axis].back() : coords[axis].front();
        p[u] = coords[u][i];
        p[v] = coords[v][j];
        return p;
      };
      for (std::size_t i = 0; i + 1 < coords[u].size(); ++i)
        for (std::size_t j = 0; j + 1 < coords[v].size(); ++j) {
          // (u, v, axis) is right-handed, so u x v points along +axis.
          if (side) {
            b.tri(at(i, j), at(i + 1, j), at(i + 1, j + 1));
            b.tri(at(i, j), at(i + 1, j + 1), at(i, j + 1));
          } else {
            b.tri(at(i, j), at(i + 1, j + 1), at(i + 1, j));
            b.tri(at(i, j), at(i, j + 1), at(i + 1, j + 1));
          }
        }
    }
  return b.mesh;
}

// Box [lo, hi] with n x n quads per face.
Mesh make_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n = 1) {
  std::vector<double> coords[3];
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i <= n; ++i) coords[a].push_back(lo[a] + (hi[a] - lo[a]) * i / n);
  return make_tensor_box(coords);
}

Mesh make_icosphere(double radius, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh m;
  for (const auto& v : {Eigen::Vector3d(-1, t, 0),
                        {1, t, 0},
                        {-1, -t, 0},
                        {1, -t, 0},
                        {0, -1, t},
                        {0, 1, t},
                        {0, -1, -t},
                        {0, 1, -t},
                        {t, 0, -1},
                        {t, 0, 1},
                        {-t, 0, -1},
                        {-t, 0, 1}})
    m.vertices.push_back(v.normalized());
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto [it, fresh] = mid.try_emplace({std::min(a, b), std::max(a, b)}, 0);
      if (fresh) {
        it->second = static_cast<int>(m.vertices.size());
        m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      }
      return it->second;
    };
    std::vector<Eigen::Vector3i> next;
    for (const Eigen::Vector3i& f : m.triangles) {
      const int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
      next.insert(next.end(), {{f[0], a, c}, {f[1], b, a}, {f[2], c, b}, {a, b, c}});
    }
    m.triangles = next;
  }
  for (auto& v : m.vertices) v *= radius;
  return m;
}

// Torus around z: major radius R, minor r.
Mesh make_torus(double R, double r, int nu, int nv) {
  Mesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

// L-shaped prism: the L (0,0),(2,0),(2,1),(1,1),(1,2),(0,2) extruded over z in [0, 1].
Mesh make_l_shape() {
  const std::vector<Eigen::Vector2d> poly = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  MeshBuilder b;
  auto P = [&](int i, double z) { return Eigen::Vector3d(poly[i % 6].x(), poly[i % 6].y(), z); };
  for (int i = 4; i < 8; ++i) {  // fan from the reflex corner (index 3)
    b.tri(P(3, 1), P(i, 1), P(i + 1, 1));
    b.tri(P(3, 0), P(i + 1, 0), P(i, 0));
  }
  for (int i = 0; i < 6; ++i) {
    b.tri(P(i, 0), P(i + 1, 0), P(i + 1, 1));
    b.tri(P(i, 0), P(i + 1, 1), P(i, 1));
  }
  return b.mesh;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}

double true_signed_distance(const Mesh& m, const Eigen::Vector3d& p) {
  const double d = brute_force_distance(m, p);
  return winding_number(m, p) > 0.5 ? -d : d;
}

SdfGridConfig config(int resolution) {
  SdfGridConfig c;
  c.resolution = resolution;
  return c;
}

struct Named {
  const char* name;
  Mesh mesh;
};
std::vector<Named> test_meshes() {
  return {{"cube", make_box({0, 0, 0}, {1, 1, 1})},
          {"sphere", make_icosphere(0.5, 2)},
          {"torus", make_torus(0.6, 0.25, 24, 12)},
          {"l-shape", make_l_shape()}};
}

// Random point whose fractional cell coordinates are in [margin, 1 - margin] (off cell faces).
Eigen::Vector3f random_off_node(const SdfGrid& g, std::mt19937& rng, float margin = 0.1f) {
  std::uniform_real_distribution<float> frac(margin, 1.0f - margin);
  Eigen::Vector3f p;
  for (int a = 0; a < 3; ++a) {
    std::uniform_int_distribution<int> cell(0, g.dims()[a] - 2);
    p[a] = g.origin()[a] + static_cast<float>(g.spacing()) * (cell(rng) + frac(rng));
  }
  return p;
}

TEST(SdfGrid, TestMeshesAreClosedAndOutward) {
  for (const Named& m : test_meshes()) EXPECT_GT(signed_volume(m.mesh), 0.0) << m.name;
  EXPECT_NEAR(signed_volume(make_l_shape()), 3.0, 1e-12);
  EXPECT_NEAR(signed_volume(make_box({0, 0, 0}, {1, 1, 1}, 5)), 1.0, 1e-12);
}

TEST(SdfGrid, GridCoversPaddedBox) {
  const Mesh m = make_box({0, 0, 0}, {2, 1, 0.5});
  SdfGridConfig c = config(41);
  c.padding = 0.1;
  const SdfGrid g = SdfGrid::build(m, c);
  EXPECT_EQ(g.dims()[0], 41);
  EXPECT_NEAR(g.spacing(), 2.2 / 40, 1e-6);
  const Eigen::Vector3d top(2.1, 1.1, 0.6);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(g.origin()[a], -0.1);
    EXPECT_GE(g.origin()[a] + g.spacing() * (g.dims()[a] - 1), top[a] - 1e-9);
    EXPECT_LT(g.origin()[a] + g.spacing() * (g.dims()[a] - 2), top[a]);  // no extra layer
  }
  EXPECT_EQ(g.node_position(0, 0, 0), g.origin().cast<double>());
  EXPECT_DOUBLE_EQ(g.band(), 3 * g.spacing());
}

// Every node vs brute force: exact inside the band, within far_error_bound() outside it, and the
// sign agrees with the winding number wherever the node is off the surface.
TEST(SdfGrid, NodesMatchBruteForce) {
  for (const Named& m : test_meshes()) {
    SdfBuildStats stats;
    const SdfGrid g = SdfGrid::build(m.mesh, config(40), &stats);
    const Eigen::Vector3i n = g.dims();
    const double bound = g.far_error_bound();
    long bad_band = 0, bad_far = 0, bad_sign = 0;
    std::size_t band_nodes = 0;
    double worst_far = 0.0;
#pragma omp parallel for reduction(+ : bad_band, bad_far, bad_sign, band_nodes) \
    reduction(max : worst_far)
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const Eigen::Vector3d p = g.node_position(i, j, k);
          const double d = brute_force_distance(m.mesh, p);
          const double v = g.node(i, j, k);
          if (d <= g.band()) {
            ++band_nodes;
            bad_band += std::abs(std::abs(v) - d) > 1e-5 * d + 1e-9;
          } else {
            const double err = std::abs(std::abs(v) - d);
            worst_far = std::max(worst_far, err);
            bad_far += err > bound * (1 + 1e-6) + 1e-7;
          }
          if (d > 1e-9) bad_sign += (v < 0) != (winding_number(m.mesh, p) > 0.5);
        }
    EXPECT_EQ(bad_band, 0) << m.name;
    EXPECT_EQ(bad_far, 0) << m.name;
    EXPECT_EQ(bad_sign, 0) << m.name;
    // The band is "all nodes within w": the count must match the brute-force count (up to nodes
    // sitting at float distance exactly w).
    EXPECT_NEAR(static_cast<double>(stats.band_nodes), static_cast<double>(band_nodes), 2.0)
        << m.name;
    EXPECT_GT(worst_far, 0.0) << m.name;  // the far field is not exact, so this checks something
    EXPECT_EQ(stats.sign_disagreements, 0u) << m.name;
  }
}

TEST(SdfGrid, ThreadCountDoesNotChangeResult) {
  const Mesh m = make_torus(0.6, 0.25, 24, 12);
  SdfGridConfig c = config(48);
  c.threads = 1;
  const SdfGrid a = SdfGrid::build(m, c);
  c.threads = 2;
  const SdfGrid b = SdfGrid::build(m, c);
  ASSERT_EQ(a.data().size(), b.data().size());
  EXPECT_EQ(std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)), 0);
  EXPECT_EQ(a.lipschitz(), b.lipschitz());
}

TEST(SdfSign, KnownPoints) {
  const SdfGrid cg = SdfGrid::build(make_box({0, 0, 0}, {1, 1, 1}), config(40));
  // Far field: node error <= sqrt(3)/2 h plus interpolation <= sqrt(3)/2 h.
  EXPECT_NEAR(cg.value({0.5f, 0.5f, 0.5f}), -0.5f, std::sqrt(3.0) * cg.spacing());
  EXPECT_NEAR(cg.value({1.05f, 0.5f, 0.5f}), 0.05f, 1e-6);  // band, on a node-aligned segment
  const Mesh torus = make_torus(0.6, 0.25, 24, 12);
  const SdfGrid tg = SdfGrid::build(torus, config(40));
  EXPECT_GT(tg.value({0, 0, 0}), 0.2f);  // the hole is outside
  // The tube is inside (its polygonal radius is about 0.24).
  EXPECT_LT(tg.value({0.6f, 0, 0}), -0.15f);
  EXPECT_LT(tg.value({0, -0.6f, 0}), -0.15f);
  const SdfGrid lg = SdfGrid::build(make_l_shape(), config(40));
  EXPECT_GT(lg.value({1.5f, 1.5f, 0.5f}), 0.4f);  // the notch is outside
  EXPECT_LT(lg.value({0.5f, 1.5f, 0.5f}), -0.4f);
  EXPECT_LT(lg.value({1.5f, 0.5f, 0.5f}), -0.4f);
}

// Rays along grid lines through mesh vertices, edges and faces: the tie-break must count a
// shared edge or vertex exactly once. h = 1.5 / 12 = 0.125 and origin -0.25 are exact in float,
// so every face, edge and vertex of these cubes lies on grid lines.
TEST(SdfSign, GridAlignedTiesCountOnce) {
  for (int n : {1, 2, 4}) {
    const Mesh m = make_box({0, 0, 0}, {1, 1, 1}, n);
    SdfGridConfig c = config(13);
    c.padding = 0.25;
    const SdfGrid g = SdfGrid::build(m, c);
    ASSERT_EQ(g.spacing(), 0.125);
    ASSERT_EQ(g.origin()[0], -0.25f);
    for (int k = 0; k < g.dims()[2]; ++k)
      for (int j = 0; j < g.dims()[1]; ++j)
        for (int i = 0; i < g.dims()[0]; ++i) {
          const Eigen::Vector3d p = g.node_position(i, j, k);
          const bool inside = (p.array() > 0).all() && (p.array() < 1).all();
          const bool on = !inside && (p.array() >= 0).all() && (p.array() <= 1).all();
          const float v = g.node(i, j, k);
          if (on)
            EXPECT_EQ(v, 0.0f) << p.transpose();
          else
            EXPECT_EQ(v < 0, inside) << "n=" << n << " node " << p.transpose();
        }
  }
}

// Every mesh vertex sits on grid lines (at node coordinates, not dyadic ones) and face diagonals
// span two cells, so rays along grid lines run through shared vertices and edges all over the
// mesh, on all three axes at once (the vote has no slack). Each must count exactly once.
TEST(SdfSign, SharedEdgesThroughNodesCountOnce) {
  const SdfGridConfig c = config(40);
  const Eigen::Vector3d top(1.0, 0.93, 0.87);  // different origins per axis: less regular
  const SdfGrid proxy = SdfGrid::build(make_box({0, 0, 0}, top), c);
  std::vector<double> coords[3];
  for (int a = 0; a < 3; ++a) {
    coords[a].push_back(0.0);
    for (int i = 0; i < proxy.dims().minCoeff(); ++i) {
      const double x = proxy.node_position(i, i, i)[a];
      if (x > 0.02 && x < top[a] - 0.02 && i % 2 == 0) coords[a].push_back(x);
    }
    coords[a].push_back(top[a]);
  }
  const Mesh m = make_tensor_box(coords);
  const SdfGrid g = SdfGrid::build(m, c);
  ASSERT_EQ(g.origin(), proxy.origin());
  ASSERT_EQ(g.spacing(), proxy.spacing());
  long bad = 0;
  for (int k = 0; k < g.dims()[2]; ++k)
    for (int j = 0; j < g.dims()[1]; ++j)
      for (int i = 0; i < g.dims()[0]; ++i) {
        const Eigen::Vector3d p = g.node_position(i, j, k);
        const bool inside = (p.array() > 0).all() && (p.array() < top.array()).all();
        bad += (g.node(i, j, k) < 0) != inside;
      }
  EXPECT_EQ(bad, 0);
}

// One triangle missing: rays through the hole flip parity on one axis only; the vote keeps the
// sign of every node away from the surface.
TEST(SdfSign, CubeWithHoleKeepsSigns) {
  Mesh m = make_box({0, 0, 0}, {1, 1, 1}, 6);
  m.triangles.erase(m.triangles.begin() + 7);
  SdfBuildStats stats;
  const SdfGrid g = SdfGrid::build(m, config(40), &stats);
  EXPECT_GT(stats.sign_disagreements, 0u);  // the hole was actually crossed
  long bad = 0, checked = 0;
  for (int k = 0; k < g.dims()[2]; ++k)
    for (int j = 0; j < g.dims()[1]; ++j)
      for (int i = 0; i < g.dims()[0]; ++i) {
        const Eigen::Vector3d p = g.node_position(i, j, k);
        if (brute_force_distance(m, p) <= 2 * g.spacing()) continue;
        const bool inside = (p.array() > 0).all() && (p.array() < 1).all();
        bad += (g.node(i, j, k) < 0) != inside;
        ++checked;
      }
  EXPECT_GT(checked, 10000);
  EXPECT_EQ(bad, 0);
}

TEST(SdfQuery, TrilinearGradientMatchesFiniteDifferences) {
  const Mesh m = make_torus(0.6, 0.25, 24, 12);
  const SdfGrid g = SdfGrid::build(m, config(40));
  std::mt19937 rng(7);
  const float eps = static_cast<float>(0.01 * g.spacing());  // stays inside the cell
  for (int t = 0; t < 500; ++t) {
    const Eigen::Vector3f p = random_off_node(g, rng);
    Eigen::Vector3f grad;
    const float v = g.value_and_gradient(p, grad);
    EXPECT_EQ(v, g.value(p));
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3f hi = p, lo = p;
      hi[a] += eps;
      lo[a] -= eps;
      // The interpolant is linear along an axis inside a cell: only float rounding remains,
      // ~2 ulp(value) / (2 eps).
      const float fd = (g.value(hi) - g.value(lo)) / (hi[a] - lo[a]);
      EXPECT_NEAR(grad[a], fd, 2e-3f) << "axis " << a;
    }
    // gradient() is documented as a central difference with step spacing / 2.
    const Eigen::Vector3f cd = g.gradient(p);
    const float s = static_cast<float>(0.5 * g.spacing());
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3f hi = p, lo = p;
      hi[a] += s;
      lo[a] -= s;
      EXPECT_NEAR(cd[a], (g.value(hi) - g.value(lo)) / (2 * s), 1e-5f);
    }
  }
}

// Interpolation error at arbitrary points. With corner weights w_n (convex), node errors e_n and
// the 1-Lipschitz true signed distance f:
//   |I(p) - f(p)| <= sum w_n |v_n - f(n)| + sum w_n |f(n) - f(p)| <= sum w_n e_n + sum w_n |n - p|,
// and sum w_n |n - p| <= sqrt(sum w_n |n - p|^2) = h sqrt(sum t_a (1 - t_a)) <= h sqrt(3)/2.
// So |I - f| <= sqrt(3)/2 h next to the surface (exact corners) and sqrt(3) h in the far field;
// the test evaluates the per-point bound, which is tighter.
TEST(SdfQuery, InterpolationWithinDerivedBound) {
  for (const Named& m : test_meshes()) {
    const SdfGrid g = SdfGrid::build(m.mesh, config(40));
    std::mt19937 rng(11);
    const double h = g.spacing();
    long bad = 0;
    for (int t = 0; t < 400; ++t) {
      const Eigen::Vector3f pf = random_off_node(g, rng, 0.0f);
      const Eigen::Vector3d p = pf.cast<double>();
      const Eigen::Vector3d u = (p - g.origin().cast<double>()) / h;
      const Eigen::Vector3i c = u.cast<int>().cwiseMin(g.dims() - Eigen::Vector3i::Constant(2));
      const Eigen::Vector3d f = u - c.cast<double>();
      double bound = 0.0;
      for (int corner = 0; corner < 8; ++corner) {
        const int dx = corner & 1, dy = (corner >> 1) & 1, dz = corner >> 2;
        const double w =
            (dx ? f.x() : 1 - f.x()) * (dy ? f.y() : 1 - f.y()) * (dz ? f.z() : 1 - f.z());
        const Eigen::Vector3d n = g.node_position(c.x() + dx, c.y() + dy, c.z() + dz);
        const double dn = brute_force_distance(m.mesh, n);
        const double node_err = dn <= g.band() ? 1e-5 * dn + 1e-9 : g.far_error_bound();
        bound += w * (node_err + (n - p).norm());
      }
      const double err = std::abs(g.value(pf) - true_signed_distance(m.mesh, p));
      bad += err > bound + 1e-6;
    }
    EXPECT_EQ(bad, 0) << m.name;
  }
}

TEST(SdfQuery, LipschitzBoundHolds) {
  const Mesh m = make_l_shape();
  const SdfGrid g = SdfGrid::build(m, config(40));
  EXPECT_GE(g.lipschitz(), std::sqrt(3.0));
  EXPECT_LT(g.lipschitz(), 4.0);  // sqrt(3) * (1 + sqrt(3)/2) is the worst a correct grid gives
  std::mt19937 rng(3);
  const Eigen::Vector3f lo = g.origin() - Eigen::Vector3f::Constant(0.3f);
  const Eigen::Vector3f span =
      (g.dims().cast<float>() * static_cast<float>(g.spacing())).array() + 0.6f;
  std::uniform_real_distribution<float> uni(0.0f, 1.0f), small(-1.0f, 1.0f);
  double worst = 0.0;
  for (int t = 0; t < 20000; ++t) {
    Eigen::Vector3f p, q;
    for (int a = 0; a < 3; ++a) p[a] = lo[a] + span[a] * uni(rng);
    const float scale = static_cast<float>(g.spacing()) * (t % 2 ? 0.3f : 3.0f);
    for (int a = 0; a < 3; ++a) q[a] = p[a] + scale * small(rng);
    const double dist = (p - q).cast<double>().norm();
    if (dist < 1e-4) continue;  // float rounding of the values dominates
    const double ratio = std::abs(double(g.value(p)) - g.value(q)) / dist;
    worst = std::max(worst, ratio);
  }
  EXPECT_LE(worst, g.lipschitz());
  EXPECT_GT(worst, 0.5);  // the pairs did probe the field
}

// Outside the box the value is value(clamp(p)) + |p - clamp(p)|, with the matching gradient.
TEST(SdfQuery, OutsideTheBox) {
  const Mesh m = make_icosphere(0.5, 2);
  const SdfGrid g = SdfGrid::build(m, config(40));
  const Eigen::Vector3f lo = g.origin();
  const Eigen::Vector3f hi =
      lo + static_cast<float>(g.spacing()) * (g.dims() - Eigen::Vector3i::Ones()).cast<float>();
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uni(-2.0f, 2.0f);
  int outside = 0;
  for (int t = 0; t < 500; ++t) {
    const Eigen::Vector3f p(uni(rng), uni(rng), uni(rng));
    const Eigen::Vector3f c = p.cwiseMax(lo).cwiseMin(hi);
    const float extra = (p - c).norm();
    if (extra == 0.0f) continue;
    ++outside;
    EXPECT_NEAR(g.value(p), g.value(c) + extra, 1e-5f);
    // An upper bound of the true distance (within the grid's own error at c).
    const double d = brute_force_distance(m, p.cast<double>());
    EXPECT_GE(g.value(p) + 2 * g.far_error_bound(), d);
    Eigen::Vector3f grad;
    EXPECT_EQ(g.value_and_gradient(p, grad), g.value(p));
    for (int a = 0; a < 3; ++a)
      if (p[a] < lo[a] || p[a] > hi[a]) {
        EXPECT_NEAR(grad[a], (p[a] - c[a]) / extra, 1e-4f);
      }
  }
  EXPECT_GT(outside, 300);
  EXPECT_TRUE(std::isnan(g.value(Eigen::Vector3f::Constant(NAN))));
  EXPECT_EQ(SdfGrid().value(Eigen::Vector3f::Zero()), INFINITY);
}

TEST(SdfGeometry, PointTriangleDistanceAndWindingNumber) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0.2, 0.8, 0.1);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::Vector3d p(2 * uni(rng), 2 * uni(rng), uni(rng));
    Eigen::Vector3d q;
    const double d = point_triangle_distance(p, a, b, c, &q);
    EXPECT_NEAR((p - q).norm(), d, 1e-12);
    // q is on the triangle and no sampled triangle point is closer.
    double best = 1e9;
    for (int i = 0; i <= 40; ++i)
      for (int j = 0; i + j <= 40; ++j)
        best = std::min(best, (p - (a + (b - a) * (i / 40.0) + (c - a) * (j / 40.0))).norm());
    EXPECT_LE(d, best + 1e-12);
    EXPECT_GE(d, best - 0.03);
  }
  // Degenerate triangles still give the segment distance.
  EXPECT_NEAR(point_triangle_distance({0.5, 1, 0}, a, b, {2, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(point_triangle_distance({0.5, 1, 0}, a, a, a), std::sqrt(1.25), 1e-12);
  const Mesh s = make_icosphere(0.5, 2);
  EXPECT_NEAR(winding_number(s, {0.1, 0.05, -0.2}), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(s, {0.9, 0.05, -0.2}), 0.0, 1e-9);
}

}  // namespace
}  // namespace cmg
