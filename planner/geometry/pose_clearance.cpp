#include "planner/geometry/pose_clearance.h"

#include <omp.h>

#include <cmath>
#include <string>

#include "models/error.h"

namespace cmg {

Pose normalized_pose_of_row(const PreparedProblem& p, const double* r) {
  Pose file;
  file.position = Eigen::Vector3d(r[0], r[1], r[2]);
  file.orientation = Eigen::Quaterniond(r[6], r[3], r[4], r[5]).normalized();
  return p.normalized.normalization.to_normalized(p.problem.path_frame.from_file(file));
}

void clearance_of_poses(const PreparedProblem& p, const double* poses, std::size_t count,
                        double* out, int threads) {
  for (std::size_t i = 0; i < count; ++i) {
    const double* r = poses + 7 * i;
    bool finite = true;
    for (int k = 0; k < 7; ++k) finite = finite && std::isfinite(r[k]);
    const double qq = r[3] * r[3] + r[4] * r[4] + r[5] * r[5] + r[6] * r[6];
    if (!finite || !(qq > 0))
      throw InputError("pose " + std::to_string(i) +
                       ": needs 7 finite numbers x y z qx qy qz qw with a non-zero quaternion");
  }
  const double scale = p.normalized.normalization.scale;
  const double offset = p.oracle->config().offset;  // the grids' clearance, not strict mode's
  const int n = threads > 0 ? threads : omp_get_max_threads();
  const auto rows = static_cast<std::ptrdiff_t>(count);
#pragma omp parallel for schedule(dynamic, 64) num_threads(n)
  for (std::ptrdiff_t i = 0; i < rows; ++i) {
    const Pose q = normalized_pose_of_row(p, poses + 7 * i);
    out[i] = (p.oracle->combined_clearance(q.isometry()) + offset) / scale;
  }
}

}  // namespace cmg
