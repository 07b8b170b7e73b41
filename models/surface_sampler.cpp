#include "models/surface_sampler.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "models/error.h"

namespace cmg {

SurfaceSamples sample_surface(const Mesh& mesh, int count, std::uint64_t seed) {
  if (count < 1) throw InputError("surface sample count must be >= 1, got " + std::to_string(count));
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
    std::size_t t = std::upper_bound(cumulative.begin(), cumulative.end(), target) - cumulative.begin();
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

}  // namespace cmg
