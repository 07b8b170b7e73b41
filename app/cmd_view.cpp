// `cmg view`: one self-contained HTML page (three.js inlined) that shows a path file's motion or
// a tree file's explored nodes, with the replay report's clearance plot and contact points.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/commands.h"
#include "app/options.h"
#include "app/view_mesh.h"
#include "app/view_page.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/configuration.h"

namespace cmg::app {
namespace {

using nlohmann::json;

struct ViewOptions {
  std::string input_file;
  std::string out_file;
  std::string problem_file;
  std::string replay_file;
  std::size_t triangles = 20000;
  double deep_fraction = 0.5;
  int contacts = 24;
  SetupOptions setup;
  CLI::App* app = nullptr;
};

std::string base64(const void* data, std::size_t bytes) {
  static const char* const digits =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((bytes + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes; i += 3) {
    const unsigned v =
        (b[i] << 16) | (i + 1 < bytes ? b[i + 1] << 8 : 0) | (i + 2 < bytes ? b[i + 2] : 0);
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < bytes ? digits[(v >> 6) & 63] : '=';
    out += i + 2 < bytes ? digits[v & 63] : '=';
  }
  return out;
}

// Little-endian float32 (the page reads them as a Float32Array; x86 and every browser host).
std::string float_array(const std::vector<float>& v) {
  return base64(v.data(), v.size() * sizeof(float));
}

json mesh_json(const ReducedMesh& r) {
  std::vector<float> positions;
  positions.reserve(3 * r.mesh.vertices.size());
  for (const auto& v : r.mesh.vertices)
    for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(v[k]));
  std::vector<std::uint32_t> indices;
  indices.reserve(3 * r.mesh.triangles.size());
  for (const auto& t : r.mesh.triangles)
    for (int k = 0; k < 3; ++k) indices.push_back(static_cast<std::uint32_t>(t[k]));
  return {{"positions", float_array(positions)},
          {"indices", base64(indices.data(), indices.size() * 4)},
          {"triangles_shown", r.mesh.triangles.size()},
          {"triangles_total", r.triangles_total},
          {"reduction", r.method()}};
}

// x y z qx qy qz qw, as in a path file (input units).
json pose_array(const Pose& p) {
  const auto& q = p.orientation;
  return {p.position.x(), p.position.y(), p.position.z(), q.x(), q.y(), q.z(), q.w()};
}

json poses_json(const std::vector<Pose>& poses) {
  json a = json::array();
  for (const auto& p : poses) a.push_back(pose_array(p));
  return a;
}

// The replay report's per-pose values with a path parameter each: the path pose index for the
// path's own poses, evenly spaced fractions for the poses replay inserted between them.
json replay_json(const std::filesystem::path& file, std::size_t path_poses, double deep_fraction) {
  json r;
  try {
    r = json::parse(read_file(file));
  } catch (const json::parse_error& e) {
    throw InputError(file.string() + ": not JSON: " + e.what());
  }
  if (!r.is_object() || !r.contains("poses") || !r["poses"].is_array() || !r.contains("delta") ||
      !r["delta"].is_number())
    throw InputError(file.string() + ": not a replay report (no 'poses' array or 'delta')");
  const json& poses = r["poses"];
  std::vector<double> s(poses.size(), -1.0);
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (poses[i].is_object() && poses[i].value("source_index", json()).is_number())
      s[i] = poses[i]["source_index"].get<double>();
  if (s.empty() || s.front() < 0 || s.back() != static_cast<double>(path_poses - 1))
    throw InputError(file.string() + ": its poses do not run from the path's first to its last (" +
                     std::to_string(path_poses) +
                     " poses): a report of another path, or of an interrupted replay?");
  for (std::size_t i = 0; i < s.size();) {  // fill the runs of inserted poses
    std::size_t j = i + 1;
    while (j < s.size() && s[j] < 0) ++j;
    if (j == s.size()) break;
    for (std::size_t k = i + 1; k < j; ++k)
      s[k] = s[i] + (s[j] - s[i]) * static_cast<double>(k - i) / static_cast<double>(j - i);
    i = j;
  }
  const auto number = [](const json& p, const char* key) {
    return p.contains(key) && p[key].is_number() ? p[key] : json(nullptr);
  };
  json sdf = json::array(), fcl = json::array(), mujoco = json::array(), param = json::array();
  json disagree = json::array();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    param.push_back(s[i]);
    sdf.push_back(number(poses[i], "sdf"));
    fcl.push_back(number(poses[i], "fcl"));
    mujoco.push_back(number(poses[i], "mujoco"));
    if (poses[i].value("disagree", false)) disagree.push_back(i);
  }
  return {{"file", std::filesystem::absolute(file).string()},
          {"verdict", r.value("verdict", std::string())},
          {"delta", r["delta"]},
          {"input_units_per_normalized_unit",
           r.value("units", json::object()).value("input_units_per_normalized_unit", 1.0)},
          {"deep_fraction", deep_fraction},
          {"s", param},
          {"sdf", sdf},
          {"fcl", fcl},
          {"mujoco", mujoco},
          {"disagree", disagree}};
}

// At most `requested_per_pose` contact points of the oracle at each path pose (evenly picked from
// its spatially ordered samples), input units: flat x y z, with each pose's first point index.
json contacts_json(const PreparedProblem& p, const Path& path, int requested_per_pose) {
  // At most 50000 points in all (0.8 MB of base64), whatever the path's length.
  const int per_pose =
      std::max<int>(1, std::min<std::size_t>(requested_per_pose, 50000 / path.poses.size()));
  const Normalization& n = p.normalized.normalization;
  std::vector<float> points;
  std::vector<std::size_t> first(path.poses.size() + 1, 0);
  std::vector<Contact> contacts;
  std::size_t total = 0;
  for (std::size_t i = 0; i < path.poses.size(); ++i) {
    first[i] = points.size() / 3;
    const std::size_t found =
        p.oracle->contacts(pose_to_config(n.to_normalized(path.poses[i])), contacts);
    total += found;
    const std::size_t keep = std::min<std::size_t>(found, per_pose);
    for (std::size_t k = 0; k < keep; ++k) {
      const Eigen::Vector3d w =
          contacts[k * found / keep].point.cast<double>() / n.scale + n.center;
      for (int d = 0; d < 3; ++d) points.push_back(static_cast<float>(w[d]));
    }
  }
  first.back() = points.size() / 3;
  return {{"per_pose_limit", per_pose},
          {"found", total},
          {"shown", points.size() / 3},
          {"first", first},
          {"points", float_array(points)},
          {"delta_input_units", n.to_input_length(p.oracle->config().delta)}};
}

struct Tree {
  std::vector<int> parents;
  std::vector<Pose> poses;
};

Tree read_tree(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot read");
  Tree t;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream row(line);
    long parent = 0;
    double v[7];
    std::string extra;
    if (!(row >> parent >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6]) ||
        (row >> extra) || parent < -1 || parent >= static_cast<long>(t.poses.size()) ||
        (parent == -1) != t.poses.empty())
      throw InputError(file.string() + ":" + std::to_string(number) +
                       ": expected 'parent x y z qx qy qz qw' with the parent an earlier node "
                       "(-1 for the first only)");
    Pose p = Pose::from_wxyz({v[0], v[1], v[2]}, v[6], v[3], v[4], v[5]);
    const double norm = p.orientation.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1) > 1e-4 || !p.position.allFinite())
      throw InputError(file.string() + ":" + std::to_string(number) +
                       ": not a finite pose with a unit quaternion");
    p.orientation.normalize();
    t.parents.push_back(static_cast<int>(parent));
    t.poses.push_back(p);
  }
  if (t.poses.empty()) throw InputError(file.string() + ": no nodes");
  return t;
}

std::filesystem::path without_extension(const std::filesystem::path& file) {
  auto f = file;
  return f.replace_extension();
}

// The resolved configuration, in the page and beside it (<out>.json).
json view_config(const ViewOptions& o, const std::filesystem::path& problem_file,
                 const std::string& replay_file) {
  return {{"format", "cmg-view-1"},
          {"input_file", std::filesystem::absolute(o.input_file).string()},
          {"problem_file", std::filesystem::absolute(problem_file).string()},
          {"replay_file", replay_file},
          {"out_file", std::filesystem::absolute(o.out_file).string()},
          {"triangles", o.triangles},
          {"deep_fraction", o.deep_fraction},
          {"contacts", o.contacts}};
}

int run_view(ViewOptions& o) {
  if (o.triangles < 4) throw InputError("view: --triangles must be at least 4");
  if (!(o.deep_fraction >= 0 && o.deep_fraction <= 10))
    throw InputError("view: --deep-fraction must be in [0, 10]");
  if (o.contacts < 0 || o.contacts > 1000)
    throw InputError("view: --contacts must be in [0, 1000]");
  const std::filesystem::path input = o.input_file;
  const bool is_tree = input.extension() == ".tree";
  if (o.out_file.empty()) o.out_file = input.string() + ".html";
  const std::filesystem::path viewer_dir = find_viewer_dir();

  json data = {{"kind", is_tree ? "tree" : "path"}};
  Path path;
  std::filesystem::path path_file;  // the path shown: the input, or the tree's solution
  json sidecar = json::object();
  std::filesystem::path problem_file;
  if (is_tree) {
    const Tree tree = read_tree(input);
    data["tree"] = {{"parents", tree.parents}, {"poses", poses_json(tree.poses)}};
    // plan --tree writes <name>.tree beside its report <name>.path.json and path <name>.path.
    const auto planned_path = without_extension(input).string() + ".path";
    if (std::filesystem::exists(sidecar_file(planned_path))) {
      sidecar = read_sidecar(planned_path);
      if (sidecar.value("solved", false) && std::filesystem::exists(planned_path))
        path_file = planned_path;
    } else if (o.problem_file.empty()) {
      throw InputError("view: " + input.string() + " has no report " +
                       sidecar_file(planned_path).string() + " beside it; pass --problem");
    }
    problem_file = !o.problem_file.empty()
                       ? std::filesystem::path(o.problem_file)
                       : sidecar_problem_file(sidecar, planned_path, "; or pass --problem");
  } else {
    path_file = input;
    auto source = path_source(input.string(), o.problem_file);
    sidecar = std::move(source.sidecar);
    problem_file = source.problem_file;
  }
  Problem problem = load_problem(problem_file);
  if (!path_file.empty()) path = read_path(path_file, sidecar_path_frame(sidecar, problem.path_frame));
  data["title"] = problem.name.empty() ? input.filename().string() : problem.name;
  data["units"] = problem.units;
  data["input_file"] = input.filename().string();
  data["static"] = mesh_json(reduce_to_budget(
      problem.static_mesh.transformed(problem.static_pose.isometry()), o.triangles));
  data["moving"] = mesh_json(reduce_to_budget(problem.moving_mesh, o.triangles));
  data["moving_centroid"] = {problem.moving_mesh.centroid().x(), problem.moving_mesh.centroid().y(),
                             problem.moving_mesh.centroid().z()};
  data["start"] = pose_array(problem.start);
  data["goal"] = pose_array(problem.goal);
  data["path"] = path.poses.empty() ? json(nullptr) : poses_json(path.poses);

  std::string replay_file;
  if (!is_tree) {  // a tree's page draws its path, without plot or contacts
    replay_file = !o.replay_file.empty() ? o.replay_file
                                         : without_extension(path_file).string() + ".replay.json";
    if (!o.replay_file.empty() && !std::filesystem::exists(replay_file))
      throw InputError("view: --replay " + replay_file + ": no such file");
    if (std::filesystem::exists(replay_file))
      data["replay"] = replay_json(replay_file, path.poses.size(), o.deep_fraction);
    else
      replay_file.clear();
  }
  if (!is_tree && o.contacts > 0) {
    apply_sidecar_setup(sidecar, *o.app, o.setup);
    PreparedProblem p = prepare_problem(problem, resolve(o.setup));
    warn_if_rescaled(sidecar, p.normalized.normalization);
    data["contacts"] = contacts_json(p, path, o.contacts);
  }
  const json config = view_config(o, problem_file, replay_file);
  data["config"] = config;
  const std::string page =
      viewer_page(viewer_dir, data, "cmg view: " + data["title"].get<std::string>());
  const std::filesystem::path out = o.out_file;
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  write_file_atomic(out, page);
  write_file_atomic(out.string() + ".json", config.dump(2) + "\n");
  std::printf("view      %s: %.2f MB, %s%s%s\n", out.string().c_str(), page.size() / 1e6,
              is_tree ? "tree" : "path", data.contains("replay") ? ", replay plot" : "",
              data.contains("contacts") ? ", contact points" : "");
  std::printf("meshes    static %zu of %zu triangles, moving %zu of %zu\n",
              data["static"]["triangles_shown"].get<std::size_t>(),
              data["static"]["triangles_total"].get<std::size_t>(),
              data["moving"]["triangles_shown"].get<std::size_t>(),
              data["moving"]["triangles_total"].get<std::size_t>());
  std::printf("config    %s.json\n", out.string().c_str());
  return kOk;
}

}  // namespace

Runner register_view(CLI::App& root) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* sub = root.add_subcommand(
      "view", "Write one self-contained HTML page (three.js inlined) showing a path or a tree");
  o->app = sub;
  sub->footer(
      "The page opens from disk with no network. Contact points come from the oracle, whose "
      "SDF settings default to the path sidecar's 'setup' (docs/viewer.md).");
  sub->add_option("input", o->input_file, "path file (sidecar <path>.json) or tree file (.tree)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", o->out_file, "HTML file to write (default: <input>.html)");
  sub->add_option("--problem", o->problem_file,
                  "problem file (default: the sidecar's problem_file)");
  sub->add_option("--replay", o->replay_file,
                  "replay report to plot (default: <name>.replay.json beside the path, if any)");
  sub->add_option("--triangles", o->triangles, "triangle budget per mesh (larger ones are reduced)")
      ->capture_default_str();
  sub->add_option("--deep-fraction", o->deep_fraction,
                  "mark poses deeper than this fraction of delta on the plot")
      ->capture_default_str();
  sub->add_option("--contacts", o->contacts, "contact points kept per path pose (0 = none)")
      ->capture_default_str();
  add_setup_options(*sub, o->setup);
  return [o]() { return run_view(*o); };
}

}  // namespace cmg::app
