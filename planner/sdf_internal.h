#pragma once
// Helpers shared by the SdfGrid translation units (sdf_grid_build.cpp, sdf_io.cpp); not public API.
#include "models/mesh.h"
#include "planner/sdf_grid.h"

namespace cmg::sdf_detail {

/// Throws InputError for an empty or malformed mesh (bad index, non-finite coordinate) or a config
/// outside the documented ranges.
void validate(const Mesh& mesh, const SdfGridConfig& config);

}  // namespace cmg::sdf_detail
