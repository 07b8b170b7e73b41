#pragma once
// Strict certificate of a path on the raw meshes (FCL 0.7, no SDF, no samples): the parts must not
// touch at any pose or anywhere along any motion between consecutive poses (lerp + slerp,
// models/pose.h `interpolate`, the way every consumer of a path moves between its poses).
//
// Along a motion a -> b no point of the moving part travels more than
//   L = |t_b - t_a| + r * angle(R_a, R_b)      (r: the moving mesh's largest vertex norm),
// and the travel is linear in the motion's parameter (lerp and slerp run at constant speed), so
// the mesh-mesh distance at s is >= max(d_a - s L, d_b - (1 - s) L) >= (d_a + d_b - L) / 2: a
// sub-motion with d_a + d_b > L is free throughout (continuous certificate). Others are bisected
// at FCL boolean + distance checks until their travel is at most `resolution`; such a sub-motion
// is accepted on the boolean checks at its ends (discrete fallback, where distances are tiny).
// FCL types stay in the .cpp.
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "models/mesh.h"
#include "models/pose.h"

namespace cmg {

struct CertifierConfig {
  /// Discrete fallback: the largest travel of any point of the moving part (normalized) between
  /// two boolean checks. 1e-3 is the step of the OMPL.app README's own FCL check and finer than
  /// OMPL's default motion resolution (0.01 x the state space's maximum extent, docs/planner.md).
  double resolution = 1e-3;
  int threads = 0;  ///< 0: all cores
};

struct CertificationReport {
  bool certified = false;    ///< every pose and every motion free, the start not nested
  bool interrupted = false;  ///< stopped by the flag: nothing is judged
  std::size_t poses = 0, motions = 0;
  std::size_t continuous_motions = 0;  ///< settled everywhere by the distance bound
  std::size_t discrete_motions = 0;    ///< some sub-motion accepted on boolean checks only
  std::uint64_t collision_checks = 0;  ///< FCL boolean mesh-mesh checks
  std::uint64_t distance_checks = 0;   ///< FCL mesh-mesh distances
  std::size_t colliding_poses = 0;     ///< poses where the meshes intersect or touch
  std::size_t colliding_motions = 0;   ///< motions with an intersection found strictly inside
  int first_colliding_pose = -1;
  int first_colliding_motion = -1;  ///< motion k runs from pose k to pose k + 1
  double first_collision_t = std::numeric_limits<double>::quiet_NaN();  ///< in that motion
  /// One part's vertex inside the other's closed mesh at the first pose (ray parity): the parts
  /// then overlap without their surfaces touching, which no surface check would see.
  bool start_nested = false;
  double min_distance = std::numeric_limits<double>::infinity();  ///< FCL, over the path's poses
  int min_distance_pose = -1;
  /// Smallest lower bound on the distance that the continuous certificate proved over a motion
  /// (over the discrete sub-motions, the smaller end distance).
  double min_certified_bound = std::numeric_limits<double>::infinity();
  double resolution = 0.0;     ///< CertifierConfig::resolution used
  double moving_radius = 0.0;  ///< r of the travel bound
  double seconds = 0.0;
};

class PathCertifier {
 public:
  /// Both meshes normalized: the static part in the world frame, the moving part in its own.
  /// Poses given to every call are of the moving part's frame; the motion between two of them
  /// moves `pivot` (a point in that frame) straight while the orientation turns: the origin of
  /// the frame the path's file is written in (models/path.h PathFrame; OMPL.app's vertex mean),
  /// so the certified motion is the one a consumer of the file interpolates.
  PathCertifier(const Mesh& static_mesh, const Mesh& moving_mesh,
                const Eigen::Vector3d& pivot = Eigen::Vector3d::Zero());
  ~PathCertifier();
  PathCertifier(const PathCertifier&) = delete;
  PathCertifier& operator=(const PathCertifier&) = delete;

  /// FCL boolean mesh-mesh check at one pose of the moving part. Thread-safe.
  bool collides(const Eigen::Isometry3d& moving_pose) const;
  /// FCL mesh-mesh distance (0 when the meshes intersect). Thread-safe.
  double distance(const Eigen::Isometry3d& moving_pose) const;
  /// The travel bound L of the motion a -> b (see above; r about the pivot).
  double travel(const Pose& a, const Pose& b) const;
  double moving_radius() const;

  /// Certifies every pose and every motion of `poses` (normalized), in parallel over the path.
  CertificationReport certify(const std::vector<Pose>& poses, const CertifierConfig& config,
                              const std::atomic<bool>* stop = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The report's JSON (`strict_certificate` in plan and replay reports); lengths normalized and,
/// with the suffix `_input_units`, divided by `scale` (normalized units per input unit).
nlohmann::json to_json(const CertificationReport& report, double scale);

}  // namespace cmg
