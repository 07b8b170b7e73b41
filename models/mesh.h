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
  std::size_t open_edges = 0;          ///< edges used by exactly one triangle
  std::size_t nonmanifold_edges = 0;   ///< edges used by three or more triangles
  std::size_t misoriented_edges = 0;   ///< manifold edges whose two triangles traverse it the same way
  double area = 0.0;
  double volume = 0.0;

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

/// Loads OBJ, STL, PLY, OFF (anything assimp reads), merges all sub-meshes, cleans it.
/// Throws InputError naming the file for: missing or unreadable file, parse failure, no triangles,
/// non-finite coordinates or ones beyond kMaxCoordinate, nothing left after removing degenerate
/// triangles.
Mesh load_mesh(const std::filesystem::path& file, MeshReport& report);

/// Writes a mesh as Wavefront OBJ (atomically: temp file + rename).
void write_obj(const Mesh& mesh, const std::filesystem::path& file);

}  // namespace cmg
