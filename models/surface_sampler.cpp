#include "models/surface_sampler.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <unordered_map>

#include "models/error.h"

namespace cmg {

SurfaceSamples sample_surface(const Mesh& mesh, int count, std::uint64_t seed) {
  if (count < 1)
    throw InputError("surface sample count must be >= 1, got " + std::to_string(count));
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0.0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    total += 0.5 * (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a).norm();
    cumulative[t] = total;
  }
  if (!(total > 0.0)) throw InputError("cannot sample a mesh with zero surface area");

  // Our own uniform mapping (53-bit mantissa) keeps samples identical across standard libraries.
  std::mt19937_64 rng(seed);
  auto uniform = [&rng]() { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  SurfaceSamples out;
  out.points.reserve(count);
  out.normals.reserve(count);
  out.triangles.reserve(count);
  for (int n = 0; n < count; ++n) {
    const double target = uniform() * total;
    std::size_t t =
        std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin();
    t = std::min(t, cumulative.size() - 1);
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    const Eigen::Vector3d& b = mesh.vertices[tri[1]];
    const Eigen::Vector3d& c = mesh.vertices[tri[2]];
    const double r1 = std::sqrt(uniform()), r2 = uniform();
    const Eigen::Vector3d p = (1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c;
    out.points.push_back(p.cast<float>());
    out.normals.push_back((b - a).cross(c - a).normalized().cast<float>());
    out.triangles.push_back(static_cast<int>(t));
  }
  return out;
}

SurfaceSamples sample_features(const Mesh& mesh, const FeatureSampling& config) {
  if (!(config.edge_spacing > 0) || !(config.crease_angle_deg >= 0))
    throw InputError("feature sampling needs edge_spacing > 0 and crease_angle_deg >= 0");
  struct EdgeFaces {
    int a, b;
    int count = 0;
    Eigen::Vector3d n0 = Eigen::Vector3d::Zero(), n1 = Eigen::Vector3d::Zero();
  };
  std::vector<Eigen::Vector3d> face_normal(mesh.triangles.size());
  std::unordered_map<std::uint64_t, EdgeFaces> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3d& a = mesh.vertices[tri[0]];
    face_normal[t] = (mesh.vertices[tri[1]] - a).cross(mesh.vertices[tri[2]] - a).normalized();
    for (int k = 0; k < 3; ++k) {
      const int i = std::min(tri[k], tri[(k + 1) % 3]), j = std::max(tri[k], tri[(k + 1) % 3]);
      EdgeFaces& e = edges[(static_cast<std::uint64_t>(i) << 32) | static_cast<std::uint32_t>(j)];
      e.a = i;
      e.b = j;
      (e.count == 0 ? e.n0 : e.n1) += face_normal[t];
      ++e.count;
    }
  }
  const double cos_crease = std::cos(config.crease_angle_deg * M_PI / 180.0);
  // Creases in a deterministic order (the hash map's order is not).
  std::vector<const EdgeFaces*> creases;
  for (const auto& [key, e] : edges) {
    const bool manifold = e.count == 2 && e.n0.allFinite() && e.n1.allFinite();
    if (!manifold || e.n0.dot(e.n1) < cos_crease) creases.push_back(&e);
  }
  std::sort(creases.begin(), creases.end(), [](const EdgeFaces* x, const EdgeFaces* y) {
    return x->a != y->a ? x->a < y->a : x->b < y->b;
  });
  SurfaceSamples out;
  std::vector<Eigen::Vector3d> vertex_normal(mesh.vertices.size(), Eigen::Vector3d::Zero());
  std::vector<char> on_crease(mesh.vertices.size(), 0);
  auto add = [&out](const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    out.points.push_back(p.cast<float>());
    const Eigen::Vector3d u = n.normalized();
    out.normals.push_back(u.allFinite() ? Eigen::Vector3f(u.cast<float>())
                                        : Eigen::Vector3f::UnitZ());
    out.triangles.push_back(-1);
  };
  for (const EdgeFaces* e : creases) {
    const Eigen::Vector3d n = e->n0 + e->n1;
    on_crease[e->a] = on_crease[e->b] = 1;
    vertex_normal[e->a] += n;
    vertex_normal[e->b] += n;
    const Eigen::Vector3d& pa = mesh.vertices[e->a];
    const Eigen::Vector3d& pb = mesh.vertices[e->b];
    const int pieces = static_cast<int>(std::ceil((pb - pa).norm() / config.edge_spacing));
    for (int k = 1; k < pieces; ++k) add(pa + (pb - pa) * (static_cast<double>(k) / pieces), n);
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (on_crease[v]) add(mesh.vertices[v], vertex_normal[v]);
  return out;
}

}  // namespace cmg
