#pragma once
// A two-part assembly problem as read from a dataset instance.json or a project scene file
// (format: docs/formats.md), and its normalization into the unit sphere.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "models/mesh.h"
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
};

/// Loads an instance.json or a scene file. Throws InputError (with the file, key and value) for
/// unknown keys, missing keys, wrong types, NaN or non-unit quaternions and unusable meshes.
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
};

NormalizedProblem normalize(const Problem& problem);

}  // namespace cmg
