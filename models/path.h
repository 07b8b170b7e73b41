#pragma once
// A motion of the moving part: poses of its mesh frame in the world, in the input's units and
// frame (the same convention as instance.json's moving.start/goal). On disk: OMPL.app `.path`
// text, one pose per line "x y z qx qy qz qw", plus a JSON sidecar "<file>.json" naming the
// problem (docs/formats.md).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "models/pose.h"

namespace cmg {

/// The frame of a path file's poses (docs/formats.md, "Path frames"). A file pose (R, t) puts the
/// moving mesh's point p at R (p - offset) + t: "mesh" (instance.json problems) has offset 0, so
/// file poses are mesh-frame poses; "omplapp_state" (OMPL.app problem files) has the robot's
/// vertex mean as offset, so the file is OMPL.app's state path and plays in OMPL.app unchanged.
/// The one conversion between the poses everything else uses and the poses in files.
struct PathFrame {
  std::string name = "mesh";
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< moving mesh frame, input units

  /// Mesh-frame pose (R, x) -> file pose (R, x + R offset).
  Pose to_file(const Pose& mesh_pose) const;
  /// File pose (R, t) -> mesh-frame pose (R, t - R offset).
  Pose from_file(const Pose& file_pose) const;
  /// The sidecar keys that name it: {"pose_frame": name, "pose_frame_offset": [x, y, z]}.
  nlohmann::json to_json() const;
};

struct Path {
  Path() = default;
  // Not an aggregate: Path{{a, b}} stays warning-free with the frame left at its default.
  Path(std::vector<Pose> mesh_poses, PathFrame file_frame = {})
      : poses(std::move(mesh_poses)), frame(std::move(file_frame)) {}

  std::vector<Pose> poses;  ///< mesh-frame poses
  /// The frame of the file the poses were read from: the motion between two poses moves its
  /// origin straight (lerp) while the orientation turns (slerp), as OMPL.app interpolates states.
  PathFrame frame;
};

/// The frame a path file's sidecar names ("pose_frame", "pose_frame_offset"), else `fallback`
/// (no sidecar, or one written before the key existed: the problem's own frame). InputError for
/// an unknown frame name or a malformed offset.
PathFrame sidecar_path_frame(const nlohmann::json& sidecar, const PathFrame& fallback);

/// Writes the text file atomically; 17 significant digits, so reading back is exact. Poses are
/// mesh-frame poses, written in `frame`.
void write_path(const Path& path, const std::filesystem::path& file, const PathFrame& frame = {});

/// Reads a path file. Blank lines and lines starting with '#' are skipped. Throws InputError
/// naming the file and line for: not 7 numbers, non-finite values, a quaternion whose norm is
/// off by more than 1e-4 (text may be rounded; it is renormalized), or no poses at all.
/// The poses are returned as mesh-frame poses, converted from `frame`.
Path read_path(const std::filesystem::path& file, const PathFrame& frame = {});

/// "<file>.json", the sidecar that describes the path.
std::filesystem::path sidecar_file(const std::filesystem::path& path_file);

/// Reads the sidecar as JSON (InputError if missing or not JSON). Keys: docs/formats.md.
nlohmann::json read_sidecar(const std::filesystem::path& path_file);

/// The sidecar's "problem_file", relative to the sidecar's folder when relative. InputError when
/// it is missing or not a string (`hint` is appended to the message, e.g. an option to use).
std::filesystem::path sidecar_problem_file(const nlohmann::json& sidecar,
                                           const std::filesystem::path& path_file,
                                           const std::string& hint = "");

/// Linear interpolation of position and slerp of orientation between poses, so that no two
/// consecutive poses differ by more than `max_translation` (input units) or `max_rotation`
/// (radians). Positions are those of path.frame's origin (a mesh-frame path: the mesh origin;
/// OMPL.app's: the vertex mean), so a shipped OMPL.app path is densified along the motion OMPL.app
/// checked. Keeps every original pose, and the frame. InputError when that takes more than 1e6
/// poses.
Path densify(const Path& path, double max_translation, double max_rotation);

/// Pieces that divide a motion of `travel` into steps of at most `resolution`: at least 1. An
/// InputError when that takes more than 1e8 pieces (or either value is not a positive number):
/// an int count would overflow (and check the motion at its ends only), or the check would never
/// end. Shared by densify, the planner's densification and its dense re-validation.
int interpolation_steps(double travel, double resolution);

}  // namespace cmg
