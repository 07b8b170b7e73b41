#pragma once
// Repair of real-world meshes between loading and validation (docs/formats.md, "Mesh repair"):
// CGAL Polygon Mesh Processing behind one function. CGAL is included only by mesh_repair.cpp.
#include <string>

#include "models/mesh.h"

namespace cmg {

/// Largest distance a border vertex is snapped, as a share of the mesh's bounding-box diagonal
/// (never more than half of the vertex's shortest edge, so no edge collapses).
inline constexpr double kSnapToleranceShare = 1e-3;
/// A hole (boundary cycle) is filled when its perimeter is at most this share of the mesh's
/// bounding-box diagonal: a missing triangle, the open end of a tube; not the rim of a bowl or
/// a missing box face, which keep their openings (and the winding-number sign).
inline constexpr double kFillHoleShare = 0.5;
/// A triangle's inner side counts as enclosed when the winding number just behind its centroid
/// is at least this (1 inside a closed surface, 1/2 next to a lone sheet).
inline constexpr double kEnclosedWinding = 0.75;
/// Below this share of the surface area enclosed, a mesh has no inside (require_inside).
inline constexpr double kMinEnclosedShare = 0.01;

/// Repairs a welded mesh (clean_mesh's output and report): one closed, outward-oriented shell
/// passes through unchanged (bit for bit). Anything else is oriented as a polygon soup, its
/// borders are stitched (border vertices within kSnapToleranceShare of the diagonal snapped
/// first), degenerate faces removed, small holes filled (kFillHoleShare), closed components
/// oriented to bound a volume, and
/// overlapping closed shells united (exact corefinement), so no face lies inside the union.
/// Fills report.repair and report.sign and recounts the edge defects, area and volume.
Mesh repair_mesh(const Mesh& welded, MeshReport& report);

/// One line of what repair_mesh did, e.g. "1008 triangles reoriented, 288 border edges stitched".
std::string repair_summary(const MeshReport& report);

/// Throws InputError when the mesh has no inside (report.repair.enclosed_share below
/// kMinEnclosedShare): `part` names it in the message ("static mesh").
void require_inside(const MeshReport& report, const std::string& part);

}  // namespace cmg
