#include "models/path.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "models/atomic_file.h"
#include "models/error.h"

namespace cmg {

Pose PathFrame::to_file(const Pose& mesh_pose) const {
  Pose p = mesh_pose;
  p.position += mesh_pose.orientation * offset;
  return p;
}

Pose PathFrame::from_file(const Pose& file_pose) const {
  Pose p = file_pose;
  p.position -= file_pose.orientation * offset;
  return p;
}

nlohmann::json PathFrame::to_json() const {
  return {{"pose_frame", name}, {"pose_frame_offset", {offset.x(), offset.y(), offset.z()}}};
}

PathFrame sidecar_path_frame(const nlohmann::json& sidecar, const PathFrame& fallback) {
  if (!sidecar.is_object() || !sidecar.contains("pose_frame")) return fallback;
  const nlohmann::json& name = sidecar["pose_frame"];
  if (!name.is_string() || (name != "mesh" && name != "omplapp_state"))
    throw InputError("path sidecar: \"pose_frame\" must be \"mesh\" or \"omplapp_state\", got " +
                     name.dump());
  PathFrame frame;
  frame.name = name.get<std::string>();
  const nlohmann::json offset = sidecar.value("pose_frame_offset", nlohmann::json());
  if (!offset.is_array() || offset.size() != 3 ||
      !std::all_of(offset.begin(), offset.end(), [](const nlohmann::json& x) {
        return x.is_number() && std::isfinite(x.get<double>());
      }))
    throw InputError("path sidecar: \"pose_frame_offset\" must be 3 finite numbers, got " +
                     offset.dump());
  frame.offset = {offset[0].get<double>(), offset[1].get<double>(), offset[2].get<double>()};
  if (frame.name == "mesh" && frame.offset != Eigen::Vector3d::Zero())
    throw InputError("path sidecar: pose_frame \"mesh\" has a non-zero pose_frame_offset " +
                     offset.dump());
  return frame;
}

void write_path(const Path& path, const std::filesystem::path& file, const PathFrame& frame) {
  std::ostringstream s;
  s.precision(17);
  for (const auto& mesh_pose : path.poses) {
    const Pose p = frame.to_file(mesh_pose);
    const auto& q = p.orientation;
    s << p.position.x() << ' ' << p.position.y() << ' ' << p.position.z() << ' ' << q.x() << ' '
      << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  write_file_atomic(file, s.str());
}

Path read_path(const std::filesystem::path& file, const PathFrame& frame) {
  std::istringstream in(read_file(file));
  Path path;
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream tokens(line);
    std::vector<double> v;
    std::string t;
    while (tokens >> t) {
      char* end = nullptr;
      const double d = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0')
        throw InputError(file.string() + ":" + std::to_string(number) + ": \"" + t +
                         "\" is not a number");
      if (!std::isfinite(d))
        throw InputError(file.string() + ":" + std::to_string(number) + ": non-finite value \"" +
                         t + "\"");
      v.push_back(d);
    }
    if (v.size() != 7)
      throw InputError(file.string() + ":" + std::to_string(number) +
                       ": expected 7 numbers (x y z qx qy qz qw), got " + std::to_string(v.size()));
    const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
    if (std::abs(norm - 1.0) > 1e-4)
      throw InputError(file.string() + ":" + std::to_string(number) +
                       ": quaternion is not unit (norm " + std::to_string(norm) + ")");
    Pose p = Pose::from_wxyz({v[0], v[1], v[2]}, v[6], v[3], v[4], v[5]);
    p.orientation.normalize();
    path.poses.push_back(frame.from_file(p));
  }
  path.frame = frame;
  if (path.poses.empty()) throw InputError("path file " + file.string() + " has no poses");
  return path;
}

std::filesystem::path sidecar_file(const std::filesystem::path& path_file) {
  return path_file.string() + ".json";
}

nlohmann::json read_sidecar(const std::filesystem::path& path_file) {
  const auto file = sidecar_file(path_file);
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw InputError("path sidecar not found: " + file.string() +
                     " (it names the problem; written by `cmg plan`)");
  try {
    return nlohmann::json::parse(read_file(file));
  } catch (const nlohmann::json::exception& e) {  // parse_error, or a number overflow
    throw InputError("path sidecar " + file.string() + " is not valid JSON: " + e.what());
  }
}

std::filesystem::path sidecar_problem_file(const nlohmann::json& sidecar,
                                           const std::filesystem::path& path_file,
                                           const std::string& hint) {
  const auto file = sidecar_file(path_file);
  if (!sidecar.is_object() || !sidecar.contains("problem_file") ||
      !sidecar["problem_file"].is_string())
    throw InputError("path sidecar " + file.string() +
                     " has no string 'problem_file' (docs/formats.md)" + hint);
  std::filesystem::path problem = sidecar["problem_file"].get<std::string>();
  if (problem.is_relative()) problem = file.parent_path() / problem;
  return problem;
}

int interpolation_steps(double travel, double resolution) {
  constexpr double kMaxSteps = 1e8;
  const double steps = std::ceil(travel / resolution);
  if (!(resolution > 0) || !(travel >= 0) || !(steps <= kMaxSteps))
    throw InputError("a motion of " + message_number(travel) + " in steps of at most " +
                     message_number(resolution) +
                     " needs more than 1e8 steps (a pose far away, or a step limit too fine)");
  return std::max(1, static_cast<int>(steps));
}

Path densify(const Path& path, double max_translation, double max_rotation) {
  if (!(max_translation > 0) || !(max_rotation > 0))
    throw InputError("densify needs positive step limits");
  Path out;
  out.frame = path.frame;
  if (path.poses.empty()) return out;
  // Counted first: each motion may take up to 1e8 steps, so a path with a far pose asked for
  // gigabytes of poses before anything was checked (found by fuzz_path). 1e6 poses are hours of
  // replay (the largest path replayed in docs/results.md has 7,503); 1e7 took 30-40 s and 600 MB
  // to build under ASan, which fuzz_path reported as hangs.
  constexpr double kMaxDensePoses = 1e6;
  std::vector<int> steps(path.poses.size(), 0);
  double total = 1;
  for (std::size_t i = 1; i < path.poses.size(); ++i) {
    const Pose a = path.frame.to_file(path.poses[i - 1]);
    const Pose b = path.frame.to_file(path.poses[i]);
    const double dt = (b.position - a.position).norm();
    const double dr = a.orientation.angularDistance(b.orientation);
    steps[i] =
        std::max(interpolation_steps(dt, max_translation), interpolation_steps(dr, max_rotation));
    total += steps[i];
  }
  if (total > kMaxDensePoses)
    throw InputError("densifying the path to steps of " + message_number(max_translation) +
                     " (input units) and " + message_number(max_rotation) + " rad needs " +
                     message_number(total) +
                     " poses, more than 1e6 (a pose far away, or a step too fine?)");
  out.poses.reserve(static_cast<std::size_t>(total));
  out.poses.push_back(path.poses.front());
  for (std::size_t i = 1; i < path.poses.size(); ++i) {
    const Pose a = path.frame.to_file(path.poses[i - 1]);
    const Pose b = path.frame.to_file(path.poses[i]);
    for (int s = 1; s < steps[i]; ++s)
      out.poses.push_back(
          path.frame.from_file(interpolate(a, b, static_cast<double>(s) / steps[i])));
    out.poses.push_back(path.poses[i]);  // exactly (the frame round trip rounds)
  }
  return out;
}

}  // namespace cmg
