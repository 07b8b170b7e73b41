#pragma once
// Helpers shared by the SdfGrid translation units (sdf_grid_build.cpp, sdf_io.cpp) and
// the oracle's surface boxes (oracle_kernels.cpp); not public API.
#include "models/mesh.h"
#include "planner/geometry/sdf_grid.h"

namespace cmg::sdf_detail {

/// Throws InputError for an empty or malformed mesh (bad index, non-finite coordinate) or a config
/// outside the documented ranges.
void validate(const Mesh& mesh, const SdfGridConfig& config);

/// Exact 1D squared distance transform (Felzenszwalb & Huttenlocher): lower envelope of parabolas
/// rooted at the finite samples (+inf marks none). f is read and overwritten; v, root (size n)
/// and z (n + 1) are scratch.
void edt_line(float* f, int n, int* v, float* root, double* z);

}  // namespace cmg::sdf_detail
