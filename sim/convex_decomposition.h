#pragma once
// Approximate convex decomposition of a part into convex pieces for MuJoCo (which collides every
// mesh as its convex hull) and for FCL's GJK/EPA penetration depth.
//
// Each piece is the hull of a surface patch and of the patch's vertices moved inward (a shell of
// thickness <= max_thickness, less where the wall is thin), so the piece's outer side is the true
// surface. Patches grow over adjacent triangles while they stay convex (every patch point behind
// every patch plane) and while no other triangle enters the hull; afterwards every piece's
// surface is sampled against the exact mesh distance and pieces that still bulge more than
// max_bulge are split. HACD (bullet extras) took 50 s on the 10k-triangle rod, hence an own
// method (docs/replay.md).
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "models/mesh.h"
#include "sim/convex_hull.h"

namespace cmg::sim {

struct DecompositionConfig {
  double max_bulge = 0.001;            ///< allowed bulge beyond the true surface (mesh units)
  double max_thickness = 0.04;         ///< inward shell thickness
  double min_thickness = 0.0005;       ///< thinner walls still get this (keeps hulls non-flat)
  double wall_fraction = 0.4;          ///< shell thickness <= this fraction of the local wall
  int max_patch_triangles = 3000;      ///< bounds hull size (MuJoCo support-function cost)
  double sample_spacing = 0.004;       ///< spacing of the bulge samples on piece surfaces
  int coverage_samples = 20000;        ///< true-surface samples for the coverage measure
  double coverage_tolerance = 0.0005;  ///< a surface point this close to a piece is covered
  std::uint64_t seed = 1;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(DecompositionConfig, max_bulge, max_thickness, min_thickness,
                                   wall_fraction, max_patch_triangles, sample_spacing,
                                   coverage_samples, coverage_tolerance, seed)

/// How well the pieces represent the part (mesh units unless stated).
struct PartFidelity {
  int pieces = 0;
  int dropped_pieces = 0;         ///< flat or failed hulls that were removed
  int unresolved_pieces = 0;      ///< single triangles whose bulge stayed above max_bulge
  double max_bulge = 0.0;         ///< max distance of a piece-surface sample outside the true solid
  double mean_piece_bulge = 0.0;  ///< mean over pieces of each piece's max
  std::size_t bulge_samples = 0;
  double missed_area_fraction = 0.0;  ///< true-surface samples not within tolerance of a piece
  double max_miss = 0.0;              ///< largest (lower-bound) distance of a missed sample
  double min_thickness = 0.0, median_thickness = 0.0;  ///< shell thickness used
  int max_piece_vertices = 0;
  int total_vertices = 0;
  double seconds = 0.0;  ///< decomposition (or cache load) time
  bool cache_hit = false;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PartFidelity, pieces, dropped_pieces, unresolved_pieces,
                                   max_bulge, mean_piece_bulge, bulge_samples, missed_area_fraction,
                                   max_miss, min_thickness, median_thickness, max_piece_vertices,
                                   total_vertices, seconds, cache_hit)
/// JSON with lengths in mesh units and, multiplied by `to_input` (1 / scale), in input units.
nlohmann::json to_json(const PartFidelity& f, double to_input);

struct Decomposition {
  std::vector<ConvexPiece> pieces;
  std::vector<int> triangle_piece;  ///< piece of each mesh triangle, -1 if dropped
  PartFidelity fidelity;
};

/// Decomposes a closed mesh (works on open ones too; their shells just have no far side).
Decomposition decompose(const Mesh& mesh, const DecompositionConfig& config);

/// Measures bulge and coverage of `d.pieces` against `mesh` into d.fidelity (keeps its
/// construction fields: thickness, counts, seconds). Independent samples (config.seed + 1).
void measure_fidelity(const Mesh& mesh, Decomposition& d, const DecompositionConfig& config);

/// decompose() + measure_fidelity(), looked up first in `cache_dir` (file
/// pieces-<hash>.bin keyed by the mesh bytes and the config). An empty cache_dir disables the
/// cache; a corrupt file is rebuilt; an unwritable folder only costs the rebuild next time.
Decomposition decompose_cached(const Mesh& mesh, const DecompositionConfig& config,
                               const std::filesystem::path& cache_dir);

/// Rebuilds planes and box of a piece from its vertices and faces.
ConvexPiece piece_from_faces(std::vector<Eigen::Vector3d> vertices,
                             std::vector<Eigen::Vector3i> faces);

}  // namespace cmg::sim
