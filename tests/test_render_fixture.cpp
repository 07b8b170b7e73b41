#include "tests/test_render_fixture.h"

#include <nlohmann/json.hpp>

#include "models/atomic_file.h"
#include "models/problem.h"

namespace cmg::test {

namespace {
const char* scene() {
  return CMG_SOURCE_DIR "/scenes/peg_in_hole.json";
}

SetupConfig small_setup() {
  SetupConfig c;
  c.sdf.resolution = 64;
  c.samples = 2000;
  return c;
}
}  // namespace

const PreparedProblem& render_problem() {
  static const PreparedProblem p = prepare_problem(load_problem(scene()), small_setup());
  return p;
}

Path render_path() {
  const Problem& pr = render_problem().problem;
  Path path;
  path.poses.push_back(pr.start);
  Pose out = pr.start;
  out.position.z() = 1.9;  // the peg's bottom is 0.1 above the block
  path.poses.push_back(out);
  Pose aside;
  aside.position = {1.2, 0.8, 2.4};
  aside.orientation = Eigen::AngleAxisd(0.5236, Eigen::Vector3d::UnitX());
  path.poses.push_back(aside);
  path.poses.push_back(pr.goal);
  return path;
}

std::filesystem::path write_render_path(const std::filesystem::path& dir) {
  const auto file = dir / "peg.path";
  write_path(render_path(), file);
  const auto& n = render_problem().normalized.normalization;
  nlohmann::json sidecar = {
      {"format", "cmg-path-1"},
      {"problem_file", std::filesystem::absolute(scene()).string()},
      {"path_file", std::filesystem::absolute(file).string()},
      {"planner", "hand-made"},
      {"seed", 0},
      {"solved", true},
      {"setup", to_json(small_setup())},
      {"normalization",
       {{"scale", n.scale},
        {"center", {n.center.x(), n.center.y(), n.center.z()}},
        {"moving_offset", {n.moving_offset.x(), n.moving_offset.y(), n.moving_offset.z()}}}}};
  write_file_atomic(sidecar_file(file), sidecar.dump(2));
  return file;
}

}  // namespace cmg::test
