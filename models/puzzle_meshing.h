#pragma once
// Mesh construction helpers of the built-in puzzles. Every builder returns a closed, welded,
// outward-oriented mesh by construction (shared vertices, no T-junctions), so the generators never
// need a welding pass and never overlap separate shells (the SDF sign uses ray parity, under which
// two overlapping closed shells would read as outside in their overlap).
#include <Eigen/Core>
#include <vector>

#include "models/mesh.h"

namespace cmg::meshing {

/// Axis-aligned box [lo, hi].
struct Box {
  Eigen::Vector3d lo;
  Eigen::Vector3d hi;
};

/// Boundary of (union of `add`) minus (union of `subtract`) as a rectilinear cell complex: every
/// box coordinate becomes a grid plane, each grid cell is solid or empty (tested at its centre),
/// and one quad (two triangles) is emitted per face between a solid and an empty cell. Throws
/// std::logic_error when the solid cells touch only along an edge or at a vertex (the boundary
/// would be non-manifold) or when the solid is empty: generators must be designed to avoid that.
Mesh cell_complex(const std::vector<Box>& add, const std::vector<Box>& subtract);

/// A planar cross-section ring of a swept tube: `center` plus radius * (cos(a) u + sin(a) v)
/// for a = 2 pi j / segments. (u, v, tangent) must be right-handed with the tangent pointing
/// along the sweep.
struct SweepSection {
  Eigen::Vector3d center;
  Eigen::Vector3d u;
  Eigen::Vector3d v;
  double radius = 0.0;
};

/// Generalized cylinder through the sections in order (consecutive sections joined by quad
/// strips; two sections with the same centre and different radii give a flat annulus, which is
/// how a flange is part of the same surface), closed by flat triangle fans at both ends.
Mesh sweep(const std::vector<SweepSection>& sections, int segments);

/// Torus centred at the origin with its axis along +x: major radius `major`, tube radius
/// `minor`. Minor-circle vertex 0 sits on the hole (innermost) circle, so the hole radius
/// major - minor is exact at the vertices; major vertex 0 lies on +y.
Mesh torus(double major, double minor, int major_segments, int minor_segments);

/// Signed volume (divergence theorem), positive for an outward-oriented closed mesh.
double signed_volume(const Mesh& mesh);

/// Area of a regular polygon of `segments` sides inscribed in a circle of radius `radius`.
double inscribed_polygon_area(double radius, int segments);

/// Largest distance between an arc of radius `radius` spanning `step_angle` and its chord:
/// radius * (1 - cos(step_angle / 2)), the polygonal approximation error of a tessellation.
double sagitta(double radius, double step_angle);

}  // namespace cmg::meshing
