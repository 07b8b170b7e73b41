#pragma once
// Triangle mesh value type, loading (assimp) with welding and validation, and basic measures.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace cmg {

/// An indexed triangle mesh. Triangles are counter-clockwise seen from outside.
struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;

  bool empty() const { return triangles.empty(); }
  /// Axis-aligned bounding box of the vertices that triangles use.
  Eigen::AlignedBox3d bounds() const;
  /// Total surface area.
  double area() const;
  /// Signed enclosed volume (positive for an outward-oriented closed mesh).
  double volume() const;
  /// Centroid of the enclosed solid (falls back to the area centroid when the volume is ~0).
  Eigen::Vector3d centroid() const;
  /// Returns a copy with every vertex mapped through `transform`.
  Mesh transformed(const Eigen::Isometry3d& transform) const;
  /// Returns a copy scaled by `scale` about the origin after translating by `translation`:
  /// p -> scale * (p + translation).
  Mesh translated_scaled(const Eigen::Vector3d& translation, double scale) const;
};

/// How the SDF grids decide inside from outside (docs/sdf.md).
enum class SignMethod {
  ray_parity,      ///< closed, non-overlapping surface: three-axis ray parity vote
  winding_number,  ///< anything else: generalized winding number >= 1/2
};
const char* to_string(SignMethod method);

/// What the repair step (models/mesh_repair.h) did to a welded mesh. All zero when it was one
/// closed, outward-oriented shell and passed through unchanged.
struct MeshRepairReport {
  bool changed = false;                   ///< the mesh was modified
  std::size_t open_edges_before = 0;      ///< edge defects of the welded mesh, before repair
  std::size_t nonmanifold_edges_before = 0;
  std::size_t misoriented_edges_before = 0;
  std::size_t components = 0;             ///< connected components after stitching
  std::size_t closed_components = 0;      ///< of which closed
  std::size_t reoriented_triangles = 0;   ///< flipped to a consistent, outward orientation
  std::size_t snapped_vertices = 0;       ///< border vertices moved onto a border vertex or edge
  std::size_t stitched_edges = 0;         ///< pairs of border edges merged into one edge
  std::size_t degenerate_triangles = 0;   ///< removed after snapping
  std::size_t filled_holes = 0;           ///< small boundary cycles closed by a flat patch
  std::size_t hole_triangles = 0;         ///< triangles of those patches
  std::size_t merged_shells = 0;          ///< overlapping closed shells united into others
  std::size_t failed_unions = 0;          ///< overlapping closed shells left as they were
  double snap_tolerance = 0.0;            ///< largest snapping distance, input units
  /// Share of the surface area whose inner side lies inside by the winding number (1 when
  /// closed). 0 for a surface that encloses nothing, e.g. one open sheet.
  double enclosed_share = 1.0;
  double seconds = 0.0;
};

/// What welding and validation found in a mesh. Defects are counted, not fatal, except where the
/// loader says otherwise (no triangles left, non-finite coordinates).
struct MeshReport {
  std::string source;                  ///< file name or generator name
  std::size_t input_vertices = 0;      ///< as read, before welding
  std::size_t input_triangles = 0;
  std::size_t vertices = 0;            ///< after welding
  std::size_t triangles = 0;           ///< after removing degenerate/duplicate triangles
  std::size_t welded_vertices = 0;     ///< duplicates merged
  std::size_t degenerate_triangles = 0;  ///< removed: repeated vertex or zero area
  std::size_t duplicate_triangles = 0;   ///< removed: same three vertices as another triangle
  std::size_t twin_triangles = 0;        ///< of which with the opposite winding (double-sided)
  std::size_t open_edges = 0;          ///< edges used by exactly one triangle
  std::size_t nonmanifold_edges = 0;   ///< edges used by three or more triangles
  std::size_t misoriented_edges = 0;   ///< manifold edges whose two triangles traverse it the same way
  double area = 0.0;
  double volume = 0.0;
  MeshRepairReport repair;
  SignMethod sign = SignMethod::ray_parity;

  bool watertight() const { return open_edges == 0 && nonmanifold_edges == 0; }
  /// Watertight and consistently oriented: what summary() calls "watertight".
  bool closed() const { return watertight() && misoriented_edges == 0; }
  /// One line, e.g. "31024 triangles, 15514 vertices, watertight".
  std::string summary() const;
};

/// Welds exactly coincident vertices, drops degenerate and duplicate triangles and unused
/// vertices, and counts edge defects. `report.source` is left to the caller.
Mesh clean_mesh(const Mesh& input, MeshReport& report);

/// Counts open, non-manifold and misoriented edges of `mesh` into `report` (other fields untouched).
void count_edge_defects(const Mesh& mesh, MeshReport& report);

/// Largest coordinate accepted in a mesh or a pose (input units): sums of squares stay finite
/// and no part of a real assembly is that far out in any unit.
inline constexpr double kMaxCoordinate = 1e12;

/// Loads OBJ, STL, PLY, OFF, COLLADA (anything assimp reads), merges all sub-meshes, cleans and
/// repairs it (repair_mesh).
/// Throws InputError naming the file for: missing or unreadable file, parse failure, no triangles,
/// non-finite coordinates or ones beyond kMaxCoordinate, nothing left after removing degenerate
/// triangles.
Mesh load_mesh(const std::filesystem::path& file, MeshReport& report);

/// Writes a mesh as Wavefront OBJ (atomically: temp file + rename).
void write_obj(const Mesh& mesh, const std::filesystem::path& file);

}  // namespace cmg
