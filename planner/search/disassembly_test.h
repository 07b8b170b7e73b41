#pragma once
// Assemble-Them-All's "disassembled" test (Tian et al. 2022, used for their success rates): the
// two parts' convex hulls do not intersect and neither part's axis-aligned bounding box (world
// frame) contains the other's. An alternative goal for `plan --goal-test disassembled`.
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "models/mesh.h"

namespace cmg {

/// The goal tests a plan or a replay accepts: "pose" (reach the goal pose) or "disassembled"
/// (this file's test). One list for the planner, the replay and their command lines.
inline bool is_goal_test(const std::string& name) {
  return name == "pose" || name == "disassembled";
}
/// A replay also accepts "none": the motion alone is judged (sim/replay.h).
inline bool is_replay_goal_test(const std::string& name) {
  return is_goal_test(name) || name == "none";
}

class DisassemblyTest {
 public:
  /// `static_part` in the world frame, `moving_part` in its own frame (both normalized); only
  /// the vertices that triangles use count (they span the hull).
  DisassemblyTest(const Mesh& static_part, const Mesh& moving_part);

  /// Both conditions at the moving part's pose.
  bool disassembled(const Eigen::Isometry3d& moving_pose) const;
  /// Exact up to GJK's tolerance (libccd, 1e-9 normalized): false when the hulls touch.
  bool hulls_disjoint(const Eigen::Isometry3d& moving_pose) const;
  /// Either world AABB contains the other (closed boxes).
  bool box_contains(const Eigen::Isometry3d& moving_pose) const;

 private:
  std::vector<Eigen::Vector3d> static_vertices_;   ///< world frame
  std::vector<Eigen::Vector3d> moving_vertices_;   ///< moving frame
  Eigen::Vector3d static_centre_, moving_centre_;  ///< bounding sphere centres
  double static_radius_ = 0, moving_radius_ = 0;
  Eigen::AlignedBox3d static_box_;
};

}  // namespace cmg
