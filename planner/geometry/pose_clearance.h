#pragma once
// The grids' clearance at many poses given as the path files give them, in parallel: what the
// Python package's Problem.clearance and bench_oracle's --poses mode time.
#include <cstddef>

#include "planner/geometry/problem_setup.h"

namespace cmg {

/// The combined clearance (both directions when the reverse one is on), in input units, of the
/// moving part at each of `count` poses: rows of 7 doubles `x y z qx qy qz qw` in input units and
/// the problem's path frame (the .path layout). Quaternions are normalized; InputError for a row
/// with a non-finite value or a zero quaternion. Runs on `threads` OpenMP threads (0: all).
void clearance_of_poses(const PreparedProblem& problem, const double* poses, std::size_t count,
                        double* out, int threads = 0);

/// The pose of row `row` (path-file layout) as a normalized pose of the moving centroid frame.
Pose normalized_pose_of_row(const PreparedProblem& problem, const double* row);

}  // namespace cmg
