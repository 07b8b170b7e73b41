#pragma once
// OMPL.app problem files (`.cfg`, as OMPL.app's resources/3D ship them): parsing, OMPL.app's
// robot frame (the robot mesh's vertex mean) and the Problem they describe (docs/formats.md,
// "OMPL.app problem files").
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "models/pose.h"
#include "models/problem.h"

namespace cmg {

/// What a problem file says, as read: poses are OMPL.app states (position of the robot's vertex
/// mean + orientation), in the file's units.
struct OmplAppConfig {
  std::string name;             ///< [problem] name ("" when absent)
  std::filesystem::path robot;  ///< as written (relative to the file's folder when relative)
  std::filesystem::path world;
  Pose start;
  Pose goal;
  std::optional<Eigen::AlignedBox3d> volume;  ///< bounds of the state's position
  std::optional<double> time_limit;           ///< [benchmark], seconds
  std::optional<double> mem_limit;            ///< [benchmark], MB
  std::optional<int> run_count;               ///< [benchmark]
  /// Known OMPL.app keys cmg does not use: "[section] key = value (line N)".
  std::vector<std::string> ignored_keys;
};

/// Parses problem-file text; `file` names it in messages ("file:line: ..."). InputError for a
/// malformed line, a key outside a section, an unknown section, an unknown key in [problem] or
/// [benchmark] (naming the closest known key), a duplicate key, a value that is not a finite
/// number, a missing required key, an incomplete or empty volume, and a rotation with theta != 0
/// about a zero or non-finite axis. Every key of [planner] is accepted and listed as ignored.
OmplAppConfig parse_omplapp_config(const std::string& text, const std::string& file);

/// The rotation by `theta` radians about `axis` (normalized here; OMPL's setAxisAngle). theta 0
/// is the identity whatever the axis; otherwise InputError (naming `where`) for an axis of zero
/// length or with a non-finite coordinate.
Eigen::Quaterniond axis_angle_rotation(double theta, const Eigen::Vector3d& axis,
                                       const std::string& where);

/// The robot's centre as OMPL.app computes it: the mean of the vertices assimp imports with
/// OMPL.app's flags (GenNormals, Triangulate, JoinIdenticalVertices, SortByPType, OptimizeGraph),
/// node transforms applied, summed in single precision in node order, as OMPL.app does.
/// InputError when the file cannot be read or has no vertices.
Eigen::Vector3d omplapp_vertex_mean(const std::filesystem::path& mesh_file);

/// True for a file name ending in ".cfg" (any case): what load_problem reads as OMPL.app's.
bool is_omplapp_problem_file(const std::filesystem::path& file);

/// Loads a problem file and its meshes: the world mesh at the identity, the robot mesh's start
/// and goal as mesh-frame poses (R, t - R c) of the states (R, t), with c the vertex mean, kept
/// as the problem's path frame ("omplapp_state"), the volume as its position bounds.
Problem load_omplapp_problem(const std::filesystem::path& file);

}  // namespace cmg
