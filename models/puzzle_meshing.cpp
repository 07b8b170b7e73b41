#include "models/puzzle_meshing.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace cmg::meshing {

namespace {

// Sorted box coordinates along one axis. Values closer than a tiny tolerance are merged so that
// parameter arithmetic (a + b - b != a) never produces sliver cells.
std::vector<double> grid_coordinates(const std::vector<Box>& add, const std::vector<Box>& subtract,
                                     int axis) {
  std::vector<double> c;
  for (const auto* list : {&add, &subtract}) {
    for (const Box& b : *list) {
      c.push_back(b.lo[axis]);
      c.push_back(b.hi[axis]);
    }
  }
  std::sort(c.begin(), c.end());
  std::vector<double> out;
  for (double x : c) {
    if (out.empty() || x - out.back() > 1e-12 * (1.0 + std::abs(x))) out.push_back(x);
  }
  return out;
}

bool contains(const Box& b, const Eigen::Vector3d& p) {
  return (p.array() > b.lo.array()).all() && (p.array() < b.hi.array()).all();
}

// True when the set bits of `mask` (cells of a 2x2x2 block, bit = dx + 2 dy + 4 dz) are
// face-connected: cells sharing a face differ in exactly one bit of their index.
bool face_connected(unsigned mask) {
  if (mask == 0) return true;
  unsigned seen = mask & (~mask + 1);  // lowest set bit
  for (bool grew = true; grew;) {
    grew = false;
    for (int c = 0; c < 8; ++c) {
      if (!(seen >> c & 1u)) continue;
      for (int bit : {1, 2, 4}) {
        const int n = c ^ bit;
        if ((mask >> n & 1u) && !(seen >> n & 1u)) {
          seen |= 1u << n;
          grew = true;
        }
      }
    }
  }
  return seen == mask;
}

}  // namespace

Mesh cell_complex(const std::vector<Box>& add, const std::vector<Box>& subtract) {
  std::array<std::vector<double>, 3> g;
  std::array<int, 3> n{};  // cells per axis
  for (int a = 0; a < 3; ++a) {
    g[a] = grid_coordinates(add, subtract, a);
    n[a] = std::max(0, static_cast<int>(g[a].size()) - 1);
  }
  const auto cell_index = [&](const std::array<int, 3>& c) {
    return (static_cast<std::size_t>(c[2]) * n[1] + c[1]) * n[0] + c[0];
  };
  std::vector<char> solid(static_cast<std::size_t>(n[0]) * n[1] * n[2], 0);
  bool any = false;
  for (int k = 0; k < n[2]; ++k) {
    for (int j = 0; j < n[1]; ++j) {
      for (int i = 0; i < n[0]; ++i) {
        const Eigen::Vector3d p(0.5 * (g[0][i] + g[0][i + 1]), 0.5 * (g[1][j] + g[1][j + 1]),
                                0.5 * (g[2][k] + g[2][k + 1]));
        const bool in =
            std::any_of(add.begin(), add.end(), [&](const Box& b) { return contains(b, p); }) &&
            std::none_of(subtract.begin(), subtract.end(),
                         [&](const Box& b) { return contains(b, p); });
        solid[cell_index({i, j, k})] = in;
        any = any || in;
      }
    }
  }
  if (!any) throw std::logic_error("cell_complex: the solid is empty");
  // Cells outside the grid are empty.
  const auto is_solid = [&](const std::array<int, 3>& c) {
    for (int a = 0; a < 3; ++a) {
      if (c[a] < 0 || c[a] >= n[a]) return false;
    }
    return solid[cell_index(c)] != 0;
  };

  // Manifold guard. Edge: the four cells around it must not alternate solid/empty. Vertex: the
  // solid cells of its 2x2x2 block, and the empty ones, must each be face-connected (otherwise
  // two pieces of surface meet at a single point).
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int i = 0; i < n[a]; ++i) {
      for (int j = 0; j <= n[b]; ++j) {
        for (int k = 0; k <= n[c]; ++k) {
          std::array<bool, 4> s{};
          const int dj[4] = {-1, 0, 0, -1}, dk[4] = {-1, -1, 0, 0};
          for (int q = 0; q < 4; ++q) {
            std::array<int, 3> idx{};
            idx[a] = i;
            idx[b] = j + dj[q];
            idx[c] = k + dk[q];
            s[q] = is_solid(idx);
          }
          if (s[0] == s[2] && s[1] == s[3] && s[0] != s[1]) {
            throw std::logic_error("cell_complex: solid cells touch along an edge only");
          }
        }
      }
    }
  }
  for (int k = 0; k <= n[2]; ++k) {
    for (int j = 0; j <= n[1]; ++j) {
      for (int i = 0; i <= n[0]; ++i) {
        unsigned mask = 0;
        for (int q = 0; q < 8; ++q) {
          if (is_solid({i - 1 + (q & 1), j - 1 + (q >> 1 & 1), k - 1 + (q >> 2 & 1)})) {
            mask |= 1u << q;
          }
        }
        if (!face_connected(mask) || !face_connected(~mask & 0xffu)) {
          throw std::logic_error("cell_complex: solid cells touch at a vertex only");
        }
      }
    }
  }

  // Emit the boundary faces; vertices are grid nodes created on first use, hence welded.
  Mesh mesh;
  std::vector<int> node(static_cast<std::size_t>(n[0] + 1) * (n[1] + 1) * (n[2] + 1), -1);
  const auto vertex = [&](const std::array<int, 3>& v) {
    const std::size_t id = (static_cast<std::size_t>(v[2]) * (n[1] + 1) + v[1]) * (n[0] + 1) + v[0];
    if (node[id] < 0) {
      node[id] = static_cast<int>(mesh.vertices.size());
      mesh.vertices.emplace_back(g[0][v[0]], g[1][v[1]], g[2][v[2]]);
    }
    return node[id];
  };
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;  // (a, b, c) right-handed: e_b x e_c = e_a
    for (int p = 0; p <= n[a]; ++p) {
      for (int j = 0; j < n[b]; ++j) {
        for (int k = 0; k < n[c]; ++k) {
          std::array<int, 3> lo{}, hi{};
          lo[a] = p - 1;
          hi[a] = p;
          lo[b] = hi[b] = j;
          lo[c] = hi[c] = k;
          const bool s_lo = is_solid(lo), s_hi = is_solid(hi);
          if (s_lo == s_hi) continue;
          std::array<int, 4> q{};
          const int db[4] = {0, 1, 1, 0}, dc[4] = {0, 0, 1, 1};
          for (int r = 0; r < 4; ++r) {
            std::array<int, 3> v{};
            v[a] = p;
            v[b] = j + db[r];
            v[c] = k + dc[r];
            q[r] = vertex(v);
          }
          // Counter-clockwise seen from +a; the solid is on the low side when the normal is +a.
          if (!s_lo) std::swap(q[1], q[3]);
          mesh.triangles.emplace_back(q[0], q[1], q[2]);
          mesh.triangles.emplace_back(q[0], q[2], q[3]);
        }
      }
    }
  }
  return mesh;
}

Mesh sweep(const std::vector<SweepSection>& sections, int segments) {
  if (sections.size() < 2 || segments < 3) throw std::logic_error("sweep: too few sections");
  Mesh mesh;
  const int ns = static_cast<int>(sections.size());
  for (const SweepSection& s : sections) {
    for (int j = 0; j < segments; ++j) {
      const double a = 2.0 * std::numbers::pi * j / segments;
      mesh.vertices.push_back(s.center + s.radius * (std::cos(a) * s.u + std::sin(a) * s.v));
    }
  }
  const auto at = [&](int i, int j) { return i * segments + (j % segments); };
  // Quad (i,j) (i,j+1) (i+1,j+1) (i+1,j): first edge along the profile, second along the
  // tangent; their cross product is the outward radial direction (or +tangent on an annulus
  // whose radius shrinks along the sweep).
  for (int i = 0; i + 1 < ns; ++i) {
    for (int j = 0; j < segments; ++j) {
      mesh.triangles.emplace_back(at(i, j), at(i, j + 1), at(i + 1, j + 1));
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i + 1, j));
    }
  }
  const int c0 = static_cast<int>(mesh.vertices.size());
  mesh.vertices.push_back(sections.front().center);
  const int c1 = c0 + 1;
  mesh.vertices.push_back(sections.back().center);
  for (int j = 0; j < segments; ++j) {
    mesh.triangles.emplace_back(c0, at(0, j + 1), at(0, j));            // faces -tangent
    mesh.triangles.emplace_back(c1, at(ns - 1, j), at(ns - 1, j + 1));  // faces +tangent
  }
  return mesh;
}

Mesh torus(double major, double minor, int major_segments, int minor_segments) {
  Mesh mesh;
  const double pi = std::numbers::pi;
  for (int i = 0; i < major_segments; ++i) {
    const double phi = 2.0 * pi * i / major_segments;
    for (int j = 0; j < minor_segments; ++j) {
      const double psi = pi + 2.0 * pi * j / minor_segments;  // j = 0: innermost (hole) circle
      const double rho = major + minor * std::cos(psi);
      mesh.vertices.emplace_back(minor * std::sin(psi), rho * std::cos(phi), rho * std::sin(phi));
    }
  }
  const auto at = [&](int i, int j) {
    return (i % major_segments) * minor_segments + (j % minor_segments);
  };
  // First edge along the major circle, second along the tube: outward normal.
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) {
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return mesh;
}

double signed_volume(const Mesh& mesh) {
  double v = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    v += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  }
  return v / 6.0;
}

double inscribed_polygon_area(double radius, int segments) {
  return 0.5 * segments * radius * radius * std::sin(2.0 * std::numbers::pi / segments);
}

double sagitta(double radius, double step_angle) {
  return radius * (1.0 - std::cos(0.5 * step_angle));
}

}  // namespace cmg::meshing
