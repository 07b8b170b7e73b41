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

/// Where a polyhedron penetrates deepest: the deepest point of a moving part inside a locally
/// flat or convex region of the other part is one of its vertices, or (edge against edge) a
/// point on one of its creased edges. Area samples miss those by up to their spacing, so the
/// oracle adds them. A crease is an edge whose faces meet at more than `crease_angle_deg`, or an
/// open / non-manifold edge; feature points are every vertex on a crease plus points along each
/// crease at most `edge_spacing` apart (endpoints excluded). Normals: the adjacent faces' mean.
struct FeatureSampling {
  double crease_angle_deg = 10.0;
  double edge_spacing = 0.01;  ///< same units as the mesh
};
SurfaceSamples sample_features(const Mesh& mesh, const FeatureSampling& config);

}  // namespace cmg
