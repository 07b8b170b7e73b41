#pragma once
// A two-part assembly problem as read from a dataset instance.json or a project scene file
// (format: docs/formats.md), and its normalization into the unit sphere.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "models/mesh.h"
#include "models/path.h"
#include "models/pose.h"

namespace cmg {

/// The problem in the input's units and frame.
struct Problem {
  std::string name;
  std::string category;
  std::string units;
  std::string description;
  std::filesystem::path source_file;  ///< the instance.json or scene file
  nlohmann::json puzzle;              ///< {type, parameters} when the meshes are generated, else null

  Mesh static_mesh;  ///< in its mesh-file frame
  MeshReport static_report;
  Pose static_pose;  ///< mesh frame -> world
  Mesh moving_mesh;  ///< in its mesh-file frame
  MeshReport moving_report;
  Pose start;  ///< moving mesh frame -> world, assembled
  Pose goal;   ///< moving mesh frame -> world, disassembled

  /// The frame of this problem's path files: "mesh" for instance.json, OMPL.app's state frame
  /// (offset = the robot's vertex mean) for an OMPL.app problem file.
  PathFrame path_frame;
  /// Bounds of the path frame's position (input units): an OMPL.app problem's `volume`, the box
  /// its planners sample the state's position in. Unset for instance.json.
  std::optional<Eigen::AlignedBox3d> position_bounds;
  /// An OMPL.app problem's [benchmark] defaults (unset for instance.json).
  std::optional<double> time_limit;  ///< seconds per run
  std::optional<double> mem_limit;   ///< MB per run
  std::optional<int> run_count;      ///< runs per planner
  /// Known OMPL.app keys that cmg does not use, as "[section] key = value (line N)".
  std::vector<std::string> ignored_keys;
};

/// Loads a problem: an OMPL.app problem file (`.cfg`, models/omplapp_problem.h) or else an
/// instance.json or scene file. Throws InputError (with the file, key and value) for unknown
/// keys, missing keys, wrong types, NaN or non-unit quaternions and unusable meshes.
Problem load_problem(const std::filesystem::path& file);

/// Parses a pose object {"position": [x,y,z], "quaternion_wxyz": [w,x,y,z]}; `where` names it in
/// error messages. The quaternion must have norm 1 within 1e-6 (it is then renormalized).
Pose parse_pose(const nlohmann::json& value, const std::string& where);
nlohmann::json pose_to_json(const Pose& pose);

/// One similarity transform p_n = scale * (p_world - center) that puts the assembled pair (static
/// part + moving part at start) in the unit sphere, and the moving part's re-centring offset.
struct Normalization {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d moving_offset = Eigen::Vector3d::Zero();  ///< moving centroid, mesh-file frame

  /// World pose of the moving mesh frame -> normalized pose of its centroid frame.
  Pose to_normalized(const Pose& world) const;
  /// Inverse of to_normalized.
  Pose to_world(const Pose& normalized) const;
  /// A point of the moving mesh's file frame in the normalized moving part's (centroid) frame.
  Eigen::Vector3d to_moving_normalized(const Eigen::Vector3d& mesh_point) const {
    return scale * (mesh_point - moving_offset);
  }
  double to_input_length(double normalized_length) const { return normalized_length / scale; }
  double to_normalized_length(double input_length) const { return input_length * scale; }
};

/// The problem in normalized units: what the planner sees.
struct NormalizedProblem {
  Mesh static_part;  ///< world frame, normalized
  Mesh moving_part;  ///< centroid frame, normalized
  Pose start;        ///< pose of the moving centroid frame
  Pose goal;
  Normalization normalization;
  /// Bounds of the moving centroid's position (normalized) from Problem::position_bounds,
  /// widened by the distance between the centroid and the path frame's origin so that every
  /// orientation is covered. Unset when the problem has no position bounds.
  std::optional<Eigen::AlignedBox3d> centroid_bounds;
};

NormalizedProblem normalize(const Problem& problem);

}  // namespace cmg
