#include "models/omplapp_problem.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "models/atomic_file.h"
#include "models/error.h"

namespace cmg {
namespace {

// The keys OMPL.app's benchmark reader declares (omplapp/benchmark/BenchmarkOptions.cpp) and the
// context parameters it passes on to the planners, split into the ones cmg reads and the ones it
// accepts without using them.
const std::vector<std::string> kPoseKeys = {"x", "y", "z", "theta", "axis.x", "axis.y", "axis.z"};
const std::vector<std::string> kVolumeKeys = {"volume.min.x", "volume.min.y", "volume.min.z",
                                              "volume.max.x", "volume.max.y", "volume.max.z"};

std::vector<std::string> used_problem_keys() {
  std::vector<std::string> keys = {"name", "robot", "world"};
  for (const char* which : {"start.", "goal."})
    for (const auto& k : kPoseKeys) keys.push_back(which + k);
  keys.insert(keys.end(), kVolumeKeys.begin(), kVolumeKeys.end());
  return keys;
}

const std::vector<std::string> kIgnoredProblemKeys = {"objective",
                                                      "objective.threshold",
                                                      "control",
                                                      "threshold",
                                                      "solution_length",
                                                      "sampler",
                                                      "longest_valid_segment_fraction",
                                                      "valid_segment_count_factor",
                                                      "nr_attempts",
                                                      "std_dev",
                                                      "nr_improve_attempts"};
const std::vector<std::string> kUsedBenchmarkKeys = {"time_limit", "mem_limit", "run_count"};
const std::vector<std::string> kIgnoredBenchmarkKeys = {"output", "save_paths"};
const std::vector<std::string> kSections = {"problem", "benchmark", "planner"};

bool contains(const std::vector<std::string>& list, const std::string& s) {
  return std::find(list.begin(), list.end(), s) != list.end();
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string closest(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = SIZE_MAX;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_distance) best_distance = d, best = k;
  }
  return best;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

struct Entry {
  std::string value;
  std::size_t line = 0;
};

class Reader {
 public:
  explicit Reader(const std::string& file) : file_(file) {}

  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw InputError(file_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(file_ + ": " + what); }

  // Sections of `key = value` lines; '#' starts a comment anywhere (boost's config files).
  void parse(const std::string& text) {
    std::istringstream in(text);
    std::string raw, section;
    std::size_t number = 0;
    while (std::getline(in, raw)) {
      ++number;
      const std::string line = trim(raw.substr(0, raw.find('#')));
      if (line.empty()) continue;
      if (line.front() == '[') {
        if (line.back() != ']') fail(number, "malformed section header \"" + line + "\"");
        section = trim(line.substr(1, line.size() - 2));
        if (!contains(kSections, section))
          fail(number, "unknown section [" + section + "] (did you mean [" +
                           closest(section, kSections) +
                           "]? sections: problem, benchmark, planner)");
        continue;
      }
      const auto eq = line.find('=');
      if (eq == std::string::npos)
        fail(number, "expected \"key = value\" or \"[section]\", got \"" + line + "\"");
      const std::string key = trim(line.substr(0, eq));
      if (key.empty()) fail(number, "a line with no key before '='");
      if (section.empty())
        fail(number, "key \"" + key +
                         "\" before any [section] (sections: problem, benchmark, "
                         "planner)");
      check_known(section, key, number);
      const std::string value = trim(line.substr(eq + 1));
      const auto [it, inserted] = entries_[section].emplace(key, Entry{value, number});
      // OMPL.app names a planner once per configuration of it ("aps=", "aps.name=APS1", ...,
      // "aps=", "aps.name=APS4"): repeats there are its format, and all of it is ignored.
      if (!inserted && section != "planner")
        fail(number, "duplicate key \"" + key + "\" in [" + section + "] (first on line " +
                         std::to_string(it->second.line) + ")");
      if (section == "planner" || contains(kIgnoredProblemKeys, key) ||
          (section == "benchmark" && contains(kIgnoredBenchmarkKeys, key)))
        ignored_.push_back("[" + section + "] " + key + (value.empty() ? "" : " = " + value) +
                           " (line " + std::to_string(number) + ")");
    }
  }

  const Entry* find(const std::string& section, const std::string& key) const {
    const auto s = entries_.find(section);
    if (s == entries_.end()) return nullptr;
    const auto e = s->second.find(key);
    return e == s->second.end() ? nullptr : &e->second;
  }

  const Entry& require(const std::string& section, const std::string& key) const {
    const Entry* e = find(section, key);
    if (!e) fail("[" + section + "] has no \"" + key + "\" (required)");
    return *e;
  }

  double number(const std::string& section, const std::string& key, const Entry& e) const {
    const std::string what = "[" + section + "] " + key + " = \"" + e.value + "\"";
    char* end = nullptr;
    const double v = std::strtod(e.value.c_str(), &end);
    if (e.value.empty() || end != e.value.c_str() + e.value.size())
      fail(e.line, what + " is not a number");
    if (!std::isfinite(v)) fail(e.line, what + " is not a finite number");
    return v;
  }

  double number(const std::string& section, const std::string& key) const {
    return number(section, key, require(section, key));
  }

  const std::vector<std::string>& ignored() const { return ignored_; }

 private:
  void check_known(const std::string& section, const std::string& key, std::size_t line) const {
    if (section == "planner") return;  // planner names and their parameters: all ignored
    std::vector<std::string> known =
        section == "problem" ? used_problem_keys() : kUsedBenchmarkKeys;
    const auto& ignored = section == "problem" ? kIgnoredProblemKeys : kIgnoredBenchmarkKeys;
    known.insert(known.end(), ignored.begin(), ignored.end());
    if (contains(known, key)) return;
    fail(line, "unknown key \"" + key + "\" in [" + section + "] (did you mean \"" +
                   closest(key, known) + "\"?)");
  }

  std::string file_;
  std::map<std::string, std::map<std::string, Entry>> entries_;
  std::vector<std::string> ignored_;
};

Pose read_state(const Reader& r, const std::string& which) {
  const std::string p = which + ".";
  // OMPL.app's planar problems (resources/2D) give x, y and theta only: an SE(2) state.
  if (!r.find("problem", p + "z") && r.find("problem", p + "x") && r.find("problem", p + "y") &&
      r.find("problem", p + "theta") && !r.find("problem", p + "axis.x"))
    r.fail(r.require("problem", p + "theta").line,
           "[problem] " + which + " is a planar (SE(2)) state: x, y and theta, no z or axis; "
           "cmg plans rigid bodies in SE(3) (give " + p + "z and " + p +
           "axis.x/y/z for a 3-D problem)");
  Pose pose;
  pose.position = {r.number("problem", p + "x"), r.number("problem", p + "y"),
                   r.number("problem", p + "z")};
  for (int i = 0; i < 3; ++i)
    if (!(std::abs(pose.position[i]) <= kMaxCoordinate))
      r.fail(r.require("problem", p + kPoseKeys[i]).line,
             "[problem] " + p + kPoseKeys[i] + " is too far from the origin: check the units");
  const Eigen::Vector3d axis(r.number("problem", p + "axis.x"), r.number("problem", p + "axis.y"),
                             r.number("problem", p + "axis.z"));
  const Entry& theta_entry = r.require("problem", p + "theta");
  const double theta = r.number("problem", p + "theta", theta_entry);
  try {
    pose.orientation = axis_angle_rotation(theta, axis, "[problem] " + which);
  } catch (const InputError& e) {
    r.fail(theta_entry.line, e.what());
  }
  return pose;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

Eigen::Quaterniond axis_angle_rotation(double theta, const Eigen::Vector3d& axis,
                                       const std::string& where) {
  if (!std::isfinite(theta)) throw InputError(where + ": theta is not finite");
  if (theta == 0) return Eigen::Quaterniond::Identity();
  const double norm = axis.norm();
  if (!axis.allFinite() || !(norm > 0) || !std::isfinite(norm))
    throw InputError(where + ": theta = " + message_number(theta) + " about the axis (" +
                     message_number(axis.x()) + ", " + message_number(axis.y()) + ", " +
                     message_number(axis.z()) + "), which has no direction");
  return Eigen::Quaterniond(Eigen::AngleAxisd(theta, axis / norm));
}

OmplAppConfig parse_omplapp_config(const std::string& text, const std::string& file) {
  Reader r(file);
  r.parse(text);
  OmplAppConfig c;
  if (const Entry* e = r.find("problem", "name")) c.name = e->value;
  for (const char* key : {"robot", "world"}) {
    const Entry& e = r.require("problem", key);
    if (e.value.empty()) r.fail(e.line, std::string("[problem] ") + key + " names no mesh file");
    (std::string(key) == "robot" ? c.robot : c.world) = e.value;
  }
  c.start = read_state(r, "start");
  c.goal = read_state(r, "goal");

  std::size_t volume_keys = 0;
  for (const auto& k : kVolumeKeys) volume_keys += r.find("problem", k) != nullptr;
  if (volume_keys > 0) {
    if (volume_keys < kVolumeKeys.size())
      for (const auto& k : kVolumeKeys) r.require("problem", k);  // names the first missing one
    Eigen::Vector3d lo, hi;
    for (int i = 0; i < 3; ++i) {
      lo[i] = r.number("problem", kVolumeKeys[i]);
      hi[i] = r.number("problem", kVolumeKeys[i + 3]);
      if (!(lo[i] < hi[i]))
        r.fail(r.require("problem", kVolumeKeys[i + 3]).line,
               "[problem] " + kVolumeKeys[i + 3] + " = " + message_number(hi[i]) +
                   " is not above " + kVolumeKeys[i] + " = " + message_number(lo[i]));
    }
    c.volume = Eigen::AlignedBox3d(lo, hi);
  }

  if (const Entry* e = r.find("benchmark", "time_limit")) {
    const double t = r.number("benchmark", "time_limit", *e);
    // The range of `cmg plan --time-limit`.
    if (!(t > 0 && t <= 1e7))
      r.fail(e->line, "[benchmark] time_limit must be in (0, 1e7] seconds, got " + e->value);
    c.time_limit = t;
  }
  if (const Entry* e = r.find("benchmark", "mem_limit")) {
    const double m = r.number("benchmark", "mem_limit", *e);
    if (!(m > 0)) r.fail(e->line, "[benchmark] mem_limit must be positive (MB), got " + e->value);
    c.mem_limit = m;
  }
  if (const Entry* e = r.find("benchmark", "run_count")) {
    const double n = r.number("benchmark", "run_count", *e);
    if (!(n >= 1 && n <= 1e6 && n == std::floor(n)))
      r.fail(e->line, "[benchmark] run_count must be an integer in [1, 1000000], got " + e->value);
    c.run_count = static_cast<int>(n);
  }
  c.ignored_keys = r.ignored();
  return c;
}

Eigen::Vector3d omplapp_vertex_mean(const std::filesystem::path& mesh_file) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(mesh_file.string(), aiProcess_GenNormals | aiProcess_Triangulate |
                                                aiProcess_JoinIdenticalVertices |
                                                aiProcess_SortByPType | aiProcess_OptimizeGraph);
  if (!scene || !scene->mRootNode || !scene->HasMeshes())
    throw InputError("cannot read mesh " + mesh_file.string() +
                     " as OMPL.app does: " + importer.GetErrorString());
  // Single precision throughout, in node order: the same rounding as OMPL.app's sceneCenter.
  aiVector3D sum(0, 0, 0);
  std::size_t count = 0;
  auto visit = [&](auto& self, const aiNode* node, aiMatrix4x4 transform) -> void {
    transform *= node->mTransformation;
    for (unsigned m = 0; m < node->mNumMeshes; ++m) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) sum += transform * mesh->mVertices[v];
      count += mesh->mNumVertices;
    }
    for (unsigned n = 0; n < node->mNumChildren; ++n) self(self, node->mChildren[n], transform);
  };
  visit(visit, scene->mRootNode, aiMatrix4x4());
  if (count == 0) throw InputError("mesh " + mesh_file.string() + " has no vertices");
  sum /= static_cast<float>(count);
  const Eigen::Vector3d mean(sum.x, sum.y, sum.z);
  if (!mean.allFinite())
    throw InputError("mesh " + mesh_file.string() + ": the vertex mean is not finite");
  return mean;
}

bool is_omplapp_problem_file(const std::filesystem::path& file) {
  return lower(file.extension().string()) == ".cfg";
}

Problem load_omplapp_problem(const std::filesystem::path& file) {
  const OmplAppConfig c = parse_omplapp_config(read_file(file), file.string());
  const std::filesystem::path folder = file.parent_path();
  auto resolve = [&](const std::filesystem::path& mesh) {
    return mesh.is_relative() ? folder / mesh : mesh;
  };
  Problem p;
  p.source_file = file;
  p.name = c.name.empty() ? file.stem().string() : c.name;
  p.category = "omplapp";
  p.description = "OMPL.app problem file";
  const std::filesystem::path robot = resolve(c.robot), world = resolve(c.world);
  p.static_mesh = load_mesh(world, p.static_report);
  p.moving_mesh = load_mesh(robot, p.moving_report);
  p.path_frame.name = "omplapp_state";
  p.path_frame.offset = omplapp_vertex_mean(robot);
  p.start = p.path_frame.from_file(c.start);
  p.goal = p.path_frame.from_file(c.goal);
  p.position_bounds = c.volume;
  p.time_limit = c.time_limit;
  p.mem_limit = c.mem_limit;
  p.run_count = c.run_count;
  p.ignored_keys = c.ignored_keys;
  return p;
}

}  // namespace cmg
