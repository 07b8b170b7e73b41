#pragma once
// Mesh reduction for `cmg view`: vertex clustering on a uniform grid, coarsened until the mesh
// fits a triangle budget, so that the written HTML stays small for dataset meshes.
#include <cstddef>
#include <string>

#include "models/mesh.h"

namespace cmg::app {

struct ReducedMesh {
  Mesh mesh;
  std::size_t triangles_total = 0;  ///< of the input mesh
  int grid_cells = 0;          ///< clustering cells along the longest box side; 0 = not reduced
  std::string method() const;  ///< says how the mesh was reduced, for the page
};

/// The mesh itself when it has at most `budget` triangles; else vertices merged per cell of the
/// finest grid (cubic cells, found by bisection on the cell count) whose clustered mesh has at
/// most `budget` triangles. A cluster's vertex is the mean of its vertices; triangles that lose
/// a corner or repeat another are dropped. `budget` must be at least 4.
ReducedMesh reduce_to_budget(const Mesh& mesh, std::size_t budget);

}  // namespace cmg::app
