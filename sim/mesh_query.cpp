#include "sim/mesh_query.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "sim/triangle.h"

namespace cmg::sim {
namespace {

using Eigen::Vector3d;

double box_distance2(const Eigen::AlignedBox3d& box, const Vector3d& p) {
  return (p - p.cwiseMax(box.min()).cwiseMin(box.max())).squaredNorm();
}

// Slab test; returns the entry parameter or +inf when the ray misses within t_max.
double ray_box(const Eigen::AlignedBox3d& box, const Vector3d& o, const Vector3d& inv_dir,
               double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int i = 0; i < 3; ++i) {
    double ta = (box.min()[i] - o[i]) * inv_dir[i], tb = (box.max()[i] - o[i]) * inv_dir[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

}  // namespace

MeshQuery::MeshQuery(const Mesh& mesh) : mesh_(mesh) {
  const int nt = static_cast<int>(mesh_.triangles.size());
  std::vector<Eigen::AlignedBox3d> boxes(nt);
  face_normal_.resize(nt);
  vertex_normal_.assign(mesh_.vertices.size(), Vector3d::Zero());
  edge_normal_.assign(3 * static_cast<std::size_t>(nt), Vector3d::Zero());
  std::map<std::pair<int, int>, Vector3d> edge_sum;
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh_.triangles[t];
    const Vector3d& a = mesh_.vertices[tri[0]];
    const Vector3d& b = mesh_.vertices[tri[1]];
    const Vector3d& c = mesh_.vertices[tri[2]];
    boxes[t] = Eigen::AlignedBox3d(a);
    boxes[t].extend(b).extend(c);
    const Vector3d n = (b - a).cross(c - a);
    face_normal_[t] = n.norm() > 0 ? Vector3d(n.normalized()) : Vector3d::Zero();
    const Vector3d* v[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
      const Vector3d e1 = (*v[(k + 1) % 3] - *v[k]).normalized();
      const Vector3d e2 = (*v[(k + 2) % 3] - *v[k]).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      vertex_normal_[tri[k]] += angle * face_normal_[t];
      const int i = tri[k], j = tri[(k + 1) % 3];
      // try_emplace: a default Eigen vector is uninitialized.
      edge_sum.try_emplace({std::min(i, j), std::max(i, j)}, Vector3d::Zero()).first->second +=
          face_normal_[t];
    }
  }
  for (auto& n : vertex_normal_)
    if (n.norm() > 0) n.normalize();
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int i = mesh_.triangles[t][k], j = mesh_.triangles[t][(k + 1) % 3];
      edge_normal_[3 * t + k] = edge_sum[{std::min(i, j), std::max(i, j)}];
    }
  tree_ = BoxTree(std::move(boxes));
}

MeshQuery::Closest MeshQuery::closest(const Vector3d& p) const {
  Closest best{std::numeric_limits<double>::infinity(), Vector3d::Zero(), -1, 6};
  const auto& nodes = tree_.nodes();
  const auto& order = tree_.order();
  if (nodes.empty()) return best;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const BoxTree::Node& n = nodes[stack[--top]];
    if (box_distance2(n.box, p) >= best.d2) continue;
    if (n.leaf()) {
      for (int i = n.begin; i < n.end; ++i) {
        const int t = order[i];
        const auto& tri = mesh_.triangles[t];
        const Vector3d& a = mesh_.vertices[tri[0]];
        const Vector3d& b = mesh_.vertices[tri[1]];
        const Vector3d& c = mesh_.vertices[tri[2]];
        double l[3];
        closest_on_triangle(p, a, b, c, l);
        const Vector3d q = l[0] * a + l[1] * b + l[2] * c;
        const double d2 = (q - p).squaredNorm();
        if (d2 < best.d2) best = {d2, q, t, 6};
      }
      continue;
    }
    // Visit the nearer child first (pushed last).
    const double dl = box_distance2(nodes[n.left].box, p);
    const double dr = box_distance2(nodes[n.right].box, p);
    if (dl < dr) {
      stack[top++] = n.right;
      stack[top++] = n.left;
    } else {
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
  }
  return best;
}

double MeshQuery::distance(const Vector3d& p, Vector3d* closest_point) const {
  const Closest c = closest(p);
  if (closest_point) *closest_point = c.point;
  return std::sqrt(c.d2);
}

double MeshQuery::signed_distance(const Vector3d& p) const {
  Closest c = closest(p);
  if (c.triangle < 0) return std::numeric_limits<double>::infinity();
  // Ericson's branch can call a point on an edge "interior" by rounding (and then the face normal
  // gives a random sign for points in the face's plane): classify by barycentric coordinates.
  const auto& tri = mesh_.triangles[c.triangle];
  const Vector3d& a = mesh_.vertices[tri[0]];
  const Vector3d& b = mesh_.vertices[tri[1]];
  const Vector3d& cc = mesh_.vertices[tri[2]];
  const Vector3d n = (b - a).cross(cc - a);
  const double n2 = n.squaredNorm();
  if (n2 > 0) {
    const double wa = (b - c.point).cross(cc - c.point).dot(n) / n2;
    const double wb = (cc - c.point).cross(a - c.point).dot(n) / n2;
    const double wc = 1.0 - wa - wb;
    constexpr double eps = 1e-9;
    const bool sa = wa < eps, sb = wb < eps, sc = wc < eps;
    const int small = sa + sb + sc;
    if (small == 0)
      c.feature = 6;
    else if (small == 1)
      c.feature = sa ? 4 : sb ? 5 : 3;
    else
      c.feature = !sa ? 0 : !sb ? 1 : 2;
  }
  Vector3d normal;
  if (c.feature == 6)
    normal = face_normal_[c.triangle];
  else if (c.feature >= 3)
    normal = edge_normal_[3 * c.triangle + (c.feature - 3)];
  else
    normal = vertex_normal_[mesh_.triangles[c.triangle][c.feature]];
  const double d = std::sqrt(c.d2);
  return (p - c.point).dot(normal) >= 0 ? d : -d;
}

double MeshQuery::raycast(const Vector3d& o, const Vector3d& dir, double t_max) const {
  const auto& nodes = tree_.nodes();
  const auto& order = tree_.order();
  if (nodes.empty()) return t_max;
  const Vector3d inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
  double best = t_max;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const BoxTree::Node& n = nodes[stack[--top]];
    if (ray_box(n.box, o, inv, best) > best) continue;
    if (!n.leaf()) {
      stack[top++] = n.left;
      stack[top++] = n.right;
      continue;
    }
    for (int i = n.begin; i < n.end; ++i) {
      // Moller-Trumbore.
      const auto& tri = mesh_.triangles[order[i]];
      const Vector3d& a = mesh_.vertices[tri[0]];
      const Vector3d e1 = mesh_.vertices[tri[1]] - a, e2 = mesh_.vertices[tri[2]] - a;
      const Vector3d pv = dir.cross(e2);
      const double det = e1.dot(pv);
      if (std::abs(det) < 1e-300) continue;
      const double inv_det = 1.0 / det;
      const Vector3d tv = o - a;
      const double u = tv.dot(pv) * inv_det;
      if (u < 0 || u > 1) continue;
      const Vector3d qv = tv.cross(e1);
      const double v = dir.dot(qv) * inv_det;
      if (v < 0 || u + v > 1) continue;
      const double t = e2.dot(qv) * inv_det;
      if (t > 0 && t < best) best = t;
    }
  }
  return best;
}

void MeshQuery::triangles_in_box(const Eigen::AlignedBox3d& box, std::vector<int>& out) const {
  tree_.query(box, [&](int t) { out.push_back(t); });
}

}  // namespace cmg::sim
