#include "models/problem.h"

#include <cmath>
#include <set>
#include <sstream>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/omplapp_problem.h"
#include "models/puzzles.h"

namespace cmg {
namespace {

using nlohmann::json;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Rejects keys outside `allowed`, naming the closest allowed key so typos are obvious.
void check_keys(const json& object, const std::set<std::string>& allowed, const std::string& where) {
  if (!object.is_object()) throw InputError(where + " must be a JSON object, got: " + object.dump());
  for (const auto& [key, value] : object.items()) {
    if (allowed.count(key)) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw InputError("unknown key \"" + key + "\" in " + where + " (allowed: " + list + ")");
  }
}

const json& require(const json& object, const std::string& key, const std::string& where) {
  if (!object.contains(key)) throw InputError("missing key \"" + key + "\" in " + where);
  return object.at(key);
}

std::string get_string(const json& object, const std::string& key, const std::string& where) {
  if (!object.contains(key)) return "";
  const json& v = object.at(key);
  if (!v.is_string()) throw InputError(where + "." + key + " must be a string, got " + v.dump());
  return v.get<std::string>();
}

std::vector<double> number_array(const json& v, std::size_t n, const std::string& where) {
  if (!v.is_array() || v.size() != n)
    throw InputError(where + " must be an array of " + std::to_string(n) + " numbers, got " +
                     v.dump());
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number()) throw InputError(where + " must hold numbers, got " + v.dump());
    const double d = x.get<double>();
    if (!std::isfinite(d)) throw InputError(where + " has a non-finite value: " + v.dump());
    out.push_back(d);
  }
  return out;
}

Mesh load_part_mesh(const json& part, const std::filesystem::path& folder, const std::string& where,
                    MeshReport& report) {
  const json& m = require(part, "mesh", where);
  if (!m.is_string()) throw InputError(where + ".mesh must be a file name, got " + m.dump());
  std::filesystem::path file = m.get<std::string>();
  if (file.is_relative()) file = folder / file;
  return load_mesh(file, report);
}

}  // namespace

Pose parse_pose(const json& value, const std::string& where) {
  check_keys(value, {"position", "quaternion_wxyz"}, where);
  const auto p = number_array(require(value, "position", where), 3, where + ".position");
  // Farther, sums of coordinates overflow (a static position of 1e308 gave a NaN radius).
  for (double x : p)
    if (!(std::abs(x) <= kMaxCoordinate))
      throw InputError(where + ".position " + value.at("position").dump() +
                       " is too far from the origin (a coordinate beyond " + fmt(kMaxCoordinate) +
                       "): check the units");
  const auto q =
      number_array(require(value, "quaternion_wxyz", where), 4, where + ".quaternion_wxyz");
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1.0) > 1e-6)
    throw InputError(where + ".quaternion_wxyz " + value.at("quaternion_wxyz").dump() +
                     " is not a unit quaternion (norm " + fmt(norm) + ")");
  Pose pose = Pose::from_wxyz({p[0], p[1], p[2]}, q[0], q[1], q[2], q[3]);
  pose.orientation.normalize();
  return pose;
}

json pose_to_json(const Pose& pose) {
  const auto& q = pose.orientation;
  return json{{"position", {pose.position.x(), pose.position.y(), pose.position.z()}},
              {"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}}};
}

Problem load_problem(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError("problem file not found: " + name);
  if (is_omplapp_problem_file(file)) return load_omplapp_problem(file);
  json root;
  try {
    root = json::parse(read_file(file));
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e400
    throw InputError("problem file " + name + " is not valid JSON: " + e.what());
  }
  const std::string where = name;
  check_keys(root,
             {"name", "category", "source", "units", "description", "static", "moving",
              "raw_xyzrpy", "notes", "puzzle"},
             where);

  Problem problem;
  problem.source_file = file;
  problem.name = get_string(root, "name", where);
  if (problem.name.empty()) problem.name = file.parent_path().filename().string();
  problem.category = get_string(root, "category", where);
  problem.units = get_string(root, "units", where);
  problem.description = get_string(root, "description", where);
  const std::filesystem::path folder = file.parent_path();

  if (root.contains("puzzle")) {
    // A generated puzzle: meshes and default poses from the generator, optional pose overrides.
    const json& pz = root.at("puzzle");
    check_keys(pz, {"type", "parameters"}, where + ": puzzle");
    const json& type = require(pz, "type", where + ": puzzle");
    if (!type.is_string()) throw InputError(where + ": puzzle.type must be a string");
    const json params = pz.contains("parameters") ? pz.at("parameters") : json::object();
    Puzzle puzzle;
    try {
      puzzle = generate_puzzle(type.get<std::string>(), params);
    } catch (const InputError& e) {
      throw InputError(where + ": " + e.what());
    }
    problem.puzzle = {{"type", puzzle.type}, {"parameters", puzzle.parameters}};
    if (problem.description.empty()) problem.description = puzzle.description;
    problem.static_mesh = clean_mesh(puzzle.static_part, problem.static_report);
    problem.static_report.source = "generated:" + puzzle.type + ":static";
    problem.moving_mesh = clean_mesh(puzzle.moving_part, problem.moving_report);
    problem.moving_report.source = "generated:" + puzzle.type + ":moving";
    problem.start = puzzle.start;
    problem.goal = puzzle.goal;
    if (root.contains("static")) {
      check_keys(root.at("static"), {"pose"}, where + ": static (generated puzzle)");
      problem.static_pose = parse_pose(root.at("static").at("pose"), where + ": static.pose");
    }
    if (root.contains("moving")) {
      const json& mv = root.at("moving");
      check_keys(mv, {"start", "goal"}, where + ": moving (generated puzzle)");
      if (mv.contains("start")) problem.start = parse_pose(mv.at("start"), where + ": moving.start");
      if (mv.contains("goal")) problem.goal = parse_pose(mv.at("goal"), where + ": moving.goal");
    }
    return problem;
  }

  const json& st = require(root, "static", where);
  check_keys(st, {"mesh", "pose"}, where + ": static");
  problem.static_mesh = load_part_mesh(st, folder, where + ": static", problem.static_report);
  if (st.contains("pose")) problem.static_pose = parse_pose(st.at("pose"), where + ": static.pose");

  const json& mv = require(root, "moving", where);
  check_keys(mv, {"mesh", "start", "goal"}, where + ": moving");
  problem.moving_mesh = load_part_mesh(mv, folder, where + ": moving", problem.moving_report);
  problem.start = parse_pose(require(mv, "start", where + ": moving"), where + ": moving.start");
  problem.goal = parse_pose(require(mv, "goal", where + ": moving"), where + ": moving.goal");
  return problem;
}

Pose Normalization::to_normalized(const Pose& world) const {
  // p_world = R p_mesh + t, p_mesh = p_local + c  =>  p_n = R (s p_local) + s (R c + t - o).
  Pose n;
  n.orientation = world.orientation;
  n.position = scale * (world.orientation * moving_offset + world.position - center);
  return n;
}

Pose Normalization::to_world(const Pose& normalized) const {
  Pose w;
  w.orientation = normalized.orientation;
  w.position = normalized.position / scale + center - normalized.orientation * moving_offset;
  return w;
}

NormalizedProblem normalize(const Problem& problem) {
  const Mesh static_world = problem.static_mesh.transformed(problem.static_pose.isometry());
  const Mesh moving_start = problem.moving_mesh.transformed(problem.start.isometry());
  Eigen::AlignedBox3d box = static_world.bounds();
  box.extend(moving_start.bounds());
  const Eigen::Vector3d center = box.center();
  double radius = 0.0;
  for (const auto& v : static_world.vertices) radius = std::max(radius, (v - center).norm());
  for (const auto& v : moving_start.vertices) radius = std::max(radius, (v - center).norm());
  if (!(radius > 0.0)) throw InputError("problem " + problem.name + " has zero extent");

  NormalizedProblem out;
  out.normalization.center = center;
  out.normalization.scale = 1.0 / radius;
  out.normalization.moving_offset = problem.moving_mesh.centroid();
  const double s = out.normalization.scale;
  out.static_part = static_world.translated_scaled(-center, s);
  out.moving_part = problem.moving_mesh.translated_scaled(-out.normalization.moving_offset, s);
  out.start = out.normalization.to_normalized(problem.start);
  out.goal = out.normalization.to_normalized(problem.goal);
  if (problem.position_bounds) {
    // The centroid sits at t + R (m - c) for a path-frame position t: within |m - c| of it.
    const double reach = (out.normalization.moving_offset - problem.path_frame.offset).norm();
    const Eigen::Vector3d widen = Eigen::Vector3d::Constant(reach);
    out.centroid_bounds =
        Eigen::AlignedBox3d(s * (problem.position_bounds->min() - widen - center),
                            s * (problem.position_bounds->max() + widen - center));
  }
  // The oracle transforms its samples in single precision, and edge checks and step counts scale
  // with the distance, so far poses are not checked meaningfully: a goal at 1e30 gave a
  // "re-validated" two-pose path (the step count overflowed: 2 checks over 1e30 units).
  constexpr double kMaxReach = 1000.0;  // assembly radii
  const double goal_reach = out.goal.position.norm();
  if (!(goal_reach <= kMaxReach))
    throw InputError("problem " + problem.name + ": the goal is " + fmt(goal_reach) +
                     " assembly radii (" + fmt(goal_reach * radius) +
                     " input units) from the assembled pair; at most " + fmt(kMaxReach) +
                     " are supported (single-precision collision checks): check the goal's units");
  for (const auto* part : {&out.static_part, &out.moving_part}) {
    const Eigen::AlignedBox3d b = part->bounds();
    const double part_radius = 0.5 * b.sizes().norm();
    if (!(part_radius * kMaxReach >= 1.0))
      throw InputError("problem " + problem.name + ": the " +
                       (part == &out.static_part ? "static" : "moving") + " part (radius " +
                       fmt(part_radius * radius) + " input units) is over " + fmt(kMaxReach) +
                       " times smaller than the start's assembly (radius " + fmt(radius) +
                       "): check the start pose and the meshes' units");
  }
  return out;
}

}  // namespace cmg
