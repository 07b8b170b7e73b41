#pragma once
// A motion of the moving part: poses of its mesh frame in the world, in the input's units and
// frame (the same convention as instance.json's moving.start/goal). On disk: OMPL.app `.path`
// text, one pose per line "x y z qx qy qz qw", plus a JSON sidecar "<file>.json" naming the
// problem (docs/formats.md).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "models/pose.h"

namespace cmg {

struct Path {
  std::vector<Pose> poses;
};

/// Writes the text file atomically; 17 significant digits, so reading back is exact.
void write_path(const Path& path, const std::filesystem::path& file);

/// Reads a path file. Blank lines and lines starting with '#' are skipped. Throws InputError
/// naming the file and line for: not 7 numbers, non-finite values, a quaternion whose norm is
/// off by more than 1e-4 (text may be rounded; it is renormalized), or no poses at all.
Path read_path(const std::filesystem::path& file);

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
/// (radians). Keeps every original pose. InputError when that takes more than 1e7 poses.
Path densify(const Path& path, double max_translation, double max_rotation);

/// Pieces that divide a motion of `travel` into steps of at most `resolution`: at least 1. An
/// InputError when that takes more than 1e8 pieces (or either value is not a positive number):
/// an int count would overflow (and check the motion at its ends only), or the check would never
/// end. Shared by densify, the planner's densification and its dense re-validation.
int interpolation_steps(double travel, double resolution);

}  // namespace cmg
