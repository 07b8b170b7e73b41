#pragma once
// How far a search has come, in terms that change before the goal is reached. On a multi-tunnel
// puzzle (Elk) the tree's distance to the goal stays put for most of the run: the part must
// thread round the other before it can move toward the goal. What does change is the set of
// poses the tree has reached: the number of distinct pose cells its nodes occupy, and how far
// (translation, rotation) any node has got from the start.
#include <cstdint>
#include <unordered_set>

#include "planner/geometry/configuration.h"

namespace cmg {

class ExplorationCoverage {
 public:
  /// Cells of `translation_cell` (normalized units) on each axis x rotation cells of about
  /// 29 degrees (unit quaternion, w >= 0, each component in steps of 0.25).
  explicit ExplorationCoverage(const Config& start, double translation_cell = 0.05);

  /// Records a node given in the oracle frame (so random rotations of the planner's frame do
  /// not move it).
  void add(const Config& q);

  std::size_t cells() const { return cells_.size(); }
  double farthest_translation() const { return farthest_translation_; }  ///< normalized units
  double farthest_rotation() const { return farthest_rotation_; }        ///< radians

 private:
  double cell_;
  Eigen::Vector3d start_position_;
  Eigen::Quaterniond start_rotation_;
  std::unordered_set<std::uint64_t> cells_;
  double farthest_translation_ = 0.0;
  double farthest_rotation_ = 0.0;
};

}  // namespace cmg
