#pragma once
// Exact nearest neighbour under d_C (wrapped angles). Linear scan over structure-of-arrays
// storage: exact by construction, vectorizable, and rebuilt in O(n) after a random rotation.
#include <vector>

#include "planner/configuration.h"

namespace cmg {

class NearestNeighbors {
 public:
  void clear();
  void add(const Config& q);  ///< ids are insertion indices
  /// Replaces every point (same ids), e.g. after the tree was re-expressed in a rotated frame.
  void rebuild(const std::vector<Config>& points);
  /// Index of the point nearest to q under d_C; -1 when empty.
  int nearest(const Config& q) const;
  std::size_t size() const { return x_[0].size(); }

 private:
  std::vector<double> x_[6];
};

}  // namespace cmg
