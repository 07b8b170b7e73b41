#include "sim/convex_hull.h"

#include "models/mesh.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

namespace cmg::sim {

double ConvexPiece::plane_distance(const Eigen::Vector3d& p) const {
  double worst = -std::numeric_limits<double>::infinity();
  for (const auto& pl : planes) worst = std::max(worst, pl.head<3>().dot(p) - pl[3]);
  return worst;
}

double ConvexPiece::volume() const {
  return Mesh{vertices, faces}.volume();
}

double ConvexPiece::area() const {
  return Mesh{vertices, faces}.area();
}

double ConvexPiece::min_width() const {
  double w = std::numeric_limits<double>::infinity();
  for (const auto& pl : planes) {
    double lo = std::numeric_limits<double>::infinity();
    for (const auto& v : vertices) lo = std::min(lo, pl.head<3>().dot(v));
    w = std::min(w, pl[3] - lo);
  }
  return vertices.empty() ? 0.0 : w;
}

std::optional<ConvexPiece> convex_hull(const std::vector<Eigen::Vector3d>& points,
                                       double min_width) {
  if (points.size() < 4) return std::nullopt;
  std::vector<coordT> coords;
  coords.reserve(points.size() * 3);
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});

  // qhull reports precision trouble on errfile; it is expected for flat inputs, so keep it quiet.
  FILE* devnull = std::fopen("/dev/null", "w");
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, devnull);
  char flags[] = "qhull Qt";
  const int code = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, flags,
                                nullptr, devnull);
  std::optional<ConvexPiece> out;
  if (code == 0) {
    ConvexPiece piece;
    std::map<int, int> remap;  // input point id -> hull vertex index
    facetT* facet;
    vertexT* vertex;
    vertexT** vertexp;
    FORALLfacets {
      int ids[3], k = 0;
      FOREACHvertex_(facet->vertices) {
        if (k < 3) ids[k] = qh_pointid(qh, vertex->point);
        ++k;
      }
      if (k != 3) continue;
      Eigen::Vector3i f;
      for (int i = 0; i < 3; ++i) {
        auto [it, inserted] = remap.try_emplace(ids[i], static_cast<int>(piece.vertices.size()));
        if (inserted) piece.vertices.push_back(points[ids[i]]);
        f[i] = it->second;
      }
      const Eigen::Vector3d n(facet->normal[0], facet->normal[1], facet->normal[2]);
      const Eigen::Vector3d& a = piece.vertices[f[0]];
      if ((piece.vertices[f[1]] - a).cross(piece.vertices[f[2]] - a).dot(n) < 0)
        std::swap(f[1], f[2]);
      piece.faces.push_back(f);
      const Eigen::Vector4d plane(n.x(), n.y(), n.z(), -facet->offset);
      const bool known = std::any_of(piece.planes.begin(), piece.planes.end(), [&](const auto& q) {
        return (q - plane).cwiseAbs().maxCoeff() < 1e-12;
      });
      if (!known) piece.planes.push_back(plane);
    }
    for (const auto& v : piece.vertices) piece.box.extend(v);
    if (!piece.faces.empty() && piece.min_width() > min_width) out = std::move(piece);
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (devnull) std::fclose(devnull);
  return out;
}

bool triangle_enters(const ConvexPiece& piece, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, double erosion) {
  // Sutherland-Hodgman clipping of the triangle by each shrunk plane.
  std::vector<Eigen::Vector3d> poly{a, b, c}, next;
  for (const auto& pl : piece.planes) {
    const Eigen::Vector3d n = pl.head<3>();
    const double d = pl[3] - erosion;
    next.clear();
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector3d& p = poly[i];
      const Eigen::Vector3d& q = poly[(i + 1) % poly.size()];
      const double sp = n.dot(p) - d, sq = n.dot(q) - d;
      if (sp <= 0) next.push_back(p);
      if ((sp < 0) != (sq < 0) && sp != sq) next.push_back(p + (q - p) * (sp / (sp - sq)));
    }
    poly.swap(next);
    if (poly.empty()) return false;
  }
  return true;
}

}  // namespace cmg::sim
