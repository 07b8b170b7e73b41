#pragma once
// Area-weighted uniform sampling of a mesh surface, deterministic for a seed.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "models/mesh.h"

namespace cmg {

struct SurfaceSamples {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;  ///< outward face normal of the sampled triangle
  std::vector<int> triangles;            ///< index of the sampled triangle
};

/// Draws `count` points uniformly by area. Throws InputError for count < 1 or a zero-area mesh.
SurfaceSamples sample_surface(const Mesh& mesh, int count, std::uint64_t seed);

}  // namespace cmg
