#include "planner/search/sparse_cells.h"

#include <cmath>

#include "planner/geometry/metric.h"

namespace cmg {

SparseCellIndex::SparseCellIndex(double cell_size) : cell_size_(cell_size) {}

void SparseCellIndex::add(const Eigen::Vector3d& t, int id) {
  // 21 bits per axis: cells of 0.01 cover +-10,000 normalized units, far beyond any workspace.
  std::uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const auto c = static_cast<std::int64_t>(std::floor(t[a] / cell_size_));
    key = (key << 21) | (static_cast<std::uint64_t>(c) & 0x1fffffULL);
  }
  const auto [it, inserted] =
      cell_of_key_.try_emplace(key, static_cast<std::uint32_t>(members_.size()));
  if (inserted) members_.emplace_back();
  members_[it->second].push_back(id);
}

int SparseCellIndex::pick(std::mt19937_64& rng) const {
  if (members_.empty()) return -1;
  const auto& cell = members_[static_cast<std::size_t>(uniform01(rng) * members_.size())];
  return cell[static_cast<std::size_t>(uniform01(rng) * cell.size())];
}

Config perturbed_config(const Config& q, double radius, std::mt19937_64& rng) {
  // Box-Muller from uniform01, so the draw is the same with every standard library.
  Config p = q;
  for (int i = 0; i < 6; i += 2) {
    const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
    const double r = radius * std::sqrt(-2.0 * std::log(u1));
    p[i] += r * std::cos(2.0 * M_PI * u2);
    p[i + 1] += r * std::sin(2.0 * M_PI * u2);
  }
  return canonical(p);
}

}  // namespace cmg
