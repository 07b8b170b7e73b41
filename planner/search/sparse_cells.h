#pragma once
// Frontier expansion for narrow tunnels: tree nodes binned by their translation (oracle frame)
// into cubic cells; a pick is uniform over the occupied cells, then uniform over the nodes of the
// cell, so a thinly filled cell (the tree's advancing tip in a tunnel) is drawn as often as the
// crowded ones. The planner extends the picked node toward a target near it (KPIECE and EST
// expand sparse regions the same way) instead of the nearest node of a global sample, whose
// Voronoi bias favours nodes on the tree's outer surface, not the tip of a tunnel.
#include <cstdint>
#include <random>
#include <unordered_map>
#include <vector>

#include "planner/geometry/configuration.h"

namespace cmg {

class SparseCellIndex {
 public:
  explicit SparseCellIndex(double cell_size);

  /// Records node `id` at translation `t` (oracle frame, so that random rotations of the
  /// planner's frame do not move it).
  void add(const Eigen::Vector3d& t, int id);

  /// A node id: a uniformly drawn occupied cell, then a uniform node of that cell; -1 if empty.
  int pick(std::mt19937_64& rng) const;

  std::size_t cells() const { return members_.size(); }

 private:
  double cell_size_;
  std::unordered_map<std::uint64_t, std::uint32_t> cell_of_key_;
  std::vector<std::vector<int>> members_;
};

/// q moved by a Gaussian of standard deviation `radius` on each translation axis and on each
/// chart angle (angles wrapped into range).
Config perturbed_config(const Config& q, double radius, std::mt19937_64& rng);

}  // namespace cmg
