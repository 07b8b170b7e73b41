#include "planner/search/exploration_coverage.h"

#include <algorithm>
#include <cmath>

namespace cmg {

namespace {

Eigen::Quaterniond chart_rotation(const Config& q) {
  return Eigen::Quaterniond(rpy_to_rotation(q[3], q[4], q[5]));
}

}  // namespace

ExplorationCoverage::ExplorationCoverage(const Config& start, double translation_cell)
    : cell_(translation_cell),
      start_position_(start.head<3>()),
      start_rotation_(chart_rotation(start)) {
  add(start);
}

void ExplorationCoverage::add(const Config& q) {
  Eigen::Quaterniond r = chart_rotation(q);
  // q and -q are one rotation: the half with w >= 0 (ties at w = 0 by the first non-zero part).
  const Eigen::Vector4d c = r.coeffs();  // x, y, z, w
  const bool flip =
      c[3] < 0 || (c[3] == 0 && (c[0] < 0 || (c[0] == 0 && (c[1] < 0 || (c[1] == 0 && c[2] < 0)))));
  const Eigen::Vector4d u = flip ? Eigen::Vector4d(-c) : c;
  // 14 bits per translation axis (cells of 0.05 span +-400 normalized units, far beyond any
  // workspace; farther nodes share the edge cells), 3 bits per quaternion component.
  std::uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const double cell = std::floor(q[a] / cell_);
    const auto k = static_cast<std::int64_t>(std::clamp(cell, -8192.0, 8191.0)) + 8192;
    key = (key << 14) | static_cast<std::uint64_t>(k);
  }
  for (int a = 0; a < 4; ++a) {
    const auto k =
        static_cast<std::uint64_t>(std::clamp(std::floor((u[a] + 1.0) / 0.25), 0.0, 7.0));
    key = (key << 3) | k;
  }
  cells_.insert(key);
  farthest_translation_ = std::max(farthest_translation_, (q.head<3>() - start_position_).norm());
  farthest_rotation_ = std::max(farthest_rotation_, r.angularDistance(start_rotation_));
}

}  // namespace cmg
