#pragma once
// Second opinion from FCL 0.7 on the original meshes: exact mesh-mesh distance while the parts
// are apart, and when they overlap (mesh distance is then 0) the penetration depth from GJK/EPA
// on the convex pieces, deepest pair first. FCL types stay in the .cpp.
#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "models/mesh.h"
#include "sim/convex_hull.h"

namespace cmg::sim {

struct FclResult {
  double value = 0.0;        ///< signed clearance: distance when apart, -depth when overlapping
  bool overlapping = false;  ///< the meshes intersect (value then comes from the pieces)
  int pairs = 0;             ///< piece pairs run through EPA
};

class FclChecker {
 public:
  /// Both meshes and pieces in normalized units; static in the world frame, moving in its own.
  FclChecker(const Mesh& static_mesh, const Mesh& moving_mesh,
             const std::vector<ConvexPiece>& static_pieces,
             const std::vector<ConvexPiece>& moving_pieces);
  ~FclChecker();
  FclChecker(const FclChecker&) = delete;
  FclChecker& operator=(const FclChecker&) = delete;

  /// Thread-safe: all per-query state is local.
  FclResult check(const Eigen::Isometry3d& moving_pose) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cmg::sim
