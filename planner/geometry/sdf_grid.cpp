// SdfGrid queries and the exact geometric references (point-triangle distance, winding number).
// The build is in sdf_grid_build.cpp, file I/O and the cache in sdf_io.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/geometry/sdf_grid.h"

namespace cmg {
namespace {

// Cell lookup shared by value() and value_and_gradient(); same formulas (and operation order) as
// GridLookup in planner/geometry/grid_lookup.h so both give bit-identical values.
struct Cell {
  const float* c;    // corner (i, j, k)
  float fu, fv, fw;  // position inside the cell, [0, 1]
  float ou, ov, ow;  // index-space offset from the box (zero inside)
  float out_norm;    // |(ou, ov, ow)|, index units
};

inline Cell locate(const Eigen::Vector3f& p, const Eigen::Vector3f& origin, float inv_h,
                   const Eigen::Vector3i& dims, const float* data) {
  const float u = (p.x() - origin.x()) * inv_h;
  const float v = (p.y() - origin.y()) * inv_h;
  const float w = (p.z() - origin.z()) * inv_h;
  // max(0, x) first so that NaN maps to 0 and the index stays in range (the value is then NaN).
  const float cu = std::min(static_cast<float>(dims[0] - 1), std::max(0.0f, u));
  const float cv = std::min(static_cast<float>(dims[1] - 1), std::max(0.0f, v));
  const float cw = std::min(static_cast<float>(dims[2] - 1), std::max(0.0f, w));
  Cell r;
  r.ou = u - cu;
  r.ov = v - cv;
  r.ow = w - cw;
  r.out_norm = std::sqrt(r.ou * r.ou + r.ov * r.ov + r.ow * r.ow);
  const int i = std::min(static_cast<int>(cu), dims[0] - 2);
  const int j = std::min(static_cast<int>(cv), dims[1] - 2);
  const int k = std::min(static_cast<int>(cw), dims[2] - 2);
  r.fu = cu - i;
  r.fv = cv - j;
  r.fw = cw - k;
  r.c = data + (static_cast<std::size_t>(k) * dims[1] + j) * dims[0] + i;
  return r;
}

}  // namespace

float SdfGrid::value(const Eigen::Vector3f& p) const {
  if (data_.empty()) return std::numeric_limits<float>::infinity();
  const Cell l = locate(p, origin_, inv_spacing_, dims_, data_.data());
  const std::size_t sy = dims_[0], sz = static_cast<std::size_t>(dims_[0]) * dims_[1];
  const float* c = l.c;
  const float c00 = c[0] + l.fu * (c[1] - c[0]);
  const float c10 = c[sy] + l.fu * (c[sy + 1] - c[sy]);
  const float c01 = c[sz] + l.fu * (c[sz + 1] - c[sz]);
  const float c11 = c[sz + sy] + l.fu * (c[sz + sy + 1] - c[sz + sy]);
  const float c0 = c00 + l.fv * (c10 - c00);
  const float c1 = c01 + l.fv * (c11 - c01);
  const float inner = c0 + l.fw * (c1 - c0);
  // Outside the box: value at the clamped point plus the distance to the box.
  // Written as == 0 so that a NaN input gives NaN.
  return l.out_norm == 0.0f ? inner : inner + static_cast<float>(spacing_) * l.out_norm;
}

float SdfGrid::value_and_gradient(const Eigen::Vector3f& p, Eigen::Vector3f& g) const {
  if (data_.empty()) {
    g.setZero();
    return std::numeric_limits<float>::infinity();
  }
  const Cell l = locate(p, origin_, inv_spacing_, dims_, data_.data());
  const std::size_t sy = dims_[0], sz = static_cast<std::size_t>(dims_[0]) * dims_[1];
  const float* c = l.c;
  const float c000 = c[0], c100 = c[1], c010 = c[sy], c110 = c[sy + 1];
  const float c001 = c[sz], c101 = c[sz + 1], c011 = c[sz + sy], c111 = c[sz + sy + 1];
  const float fu = l.fu, fv = l.fv, fw = l.fw;
  const float c00 = c000 + fu * (c100 - c000), c10 = c010 + fu * (c110 - c010);
  const float c01 = c001 + fu * (c101 - c001), c11 = c011 + fu * (c111 - c011);
  const float c0 = c00 + fv * (c10 - c00), c1 = c01 + fv * (c11 - c01);
  const float gx0 = (c100 - c000) + fv * ((c110 - c010) - (c100 - c000));
  const float gx1 = (c101 - c001) + fv * ((c111 - c011) - (c101 - c001));
  g.x() = (gx0 + fw * (gx1 - gx0)) * inv_spacing_;
  g.y() = ((c10 - c00) + fw * ((c11 - c01) - (c10 - c00))) * inv_spacing_;
  g.z() = (c1 - c0) * inv_spacing_;
  const float inner = c0 + fw * (c1 - c0);
  if (l.out_norm != 0.0f) {
    // Along a clamped axis only the distance-to-box term varies.
    const float o[3] = {l.ou, l.ov, l.ow};
    for (int a = 0; a < 3; ++a)
      if (o[a] != 0.0f) g[a] = o[a] / l.out_norm;
    return inner + static_cast<float>(spacing_) * l.out_norm;
  }
  return inner;
}

Eigen::Vector3f SdfGrid::gradient(const Eigen::Vector3f& p) const {
  const float step = static_cast<float>(0.5 * spacing_);
  Eigen::Vector3f g;
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3f hi = p, lo = p;
    hi[a] += step;
    lo[a] -= step;
    g[a] = (value(hi) - value(lo)) / (2.0f * step);
  }
  return g;
}

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                               Eigen::Vector3d* closest) {
  // Ericson, Real-Time Collision Detection, 5.1.5: find the Voronoi region of p.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  Eigen::Vector3d q;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  if (d1 <= 0.0 && d2 <= 0.0) {
    q = a;
  } else if (d3 >= 0.0 && d4 <= d3) {
    q = b;
  } else if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    q = a + (d1 / (d1 - d3)) * ab;
  } else if (d6 >= 0.0 && d5 <= d6) {
    q = c;
  } else if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    q = a + (d2 / (d2 - d6)) * ac;
  } else if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    q = b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  } else if (va + vb + vc > 0.0) {
    const double denom = 1.0 / (va + vb + vc);
    q = a + ab * (vb * denom) + ac * (vc * denom);
  } else {
    // Degenerate (collinear) triangle that slipped past the edge tests: closest of its edges.
    auto on_segment = [&p](const Eigen::Vector3d& s, const Eigen::Vector3d& e) {
      const Eigen::Vector3d d = e - s;
      const double len2 = d.squaredNorm();
      const double t = len2 > 0.0 ? std::clamp((p - s).dot(d) / len2, 0.0, 1.0) : 0.0;
      return Eigen::Vector3d(s + t * d);
    };
    q = on_segment(a, b);
    for (const Eigen::Vector3d& r : {on_segment(b, c), on_segment(c, a)})
      if ((r - p).squaredNorm() < (q - p).squaredNorm()) q = r;
  }
  if (closest) *closest = q;
  return (p - q).norm();
}

double brute_force_distance(const Mesh& mesh, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3i& t : mesh.triangles)
    best = std::min(best, point_triangle_distance(p, mesh.vertices[t[0]], mesh.vertices[t[1]],
                                                  mesh.vertices[t[2]]));
  return best;
}

double winding_number(const Mesh& mesh, const Eigen::Vector3d& p) {
  // Van Oosterom & Strackee: tan(omega/2) = a.(b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| +
  // (c.a)|b|).
  double total = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]] - p, b = mesh.vertices[t[1]] - p,
                          c = mesh.vertices[t[2]] - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(num, den);
  }
  return total / (4.0 * 3.14159265358979323846);
}

}  // namespace cmg
