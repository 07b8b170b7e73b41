#include "sim/replay_input.h"

#include "models/error.h"
#include "planner/search/disassembly_test.h"
#include "sim/replay.h"

namespace cmg::sim {

using nlohmann::json;

ReplayInput read_replay_input(const std::filesystem::path& path_file, const ReplayInputOptions& o,
                              const std::atomic<bool>* stop) {
  ReplayInput in;
  // With a problem file the sidecar is optional (OMPL.app's shipped .path files have none).
  in.sidecar = json::object();
  const bool has_sidecar = std::filesystem::exists(sidecar_file(path_file));
  if (!has_sidecar && o.problem_file.empty())
    throw InputError("path sidecar not found: " + sidecar_file(path_file).string() +
                     " (it names the problem; written by `cmg plan`); or give the problem with "
                     "--problem FILE");
  if (has_sidecar) in.sidecar = read_sidecar(path_file);
  const json& sidecar = in.sidecar;
  in.problem_file = o.problem_file.empty()
                        ? sidecar_problem_file(sidecar, path_file, "; or pass --problem")
                        : std::filesystem::path(o.problem_file);
  Problem problem = load_problem(in.problem_file);
  if (o.loaded) o.loaded(problem);
  in.frame = sidecar_path_frame(sidecar, problem.path_frame);
  in.path = read_path(path_file, in.frame);

  in.setup = setup_from_json(sidecar.value("setup", json()));
  if (o.sdf_resolution > 0) in.setup.sdf.resolution = o.sdf_resolution;
  in.setup.sdf.threads = o.threads;
  in.setup.cache_dir = o.no_cache            ? std::filesystem::path()
                       : o.cache_dir.empty() ? default_cache_dir()
                                             : std::filesystem::path(o.cache_dir);
  if (sidecar.contains("parameters") && sidecar["parameters"].is_object())
    in.goal_test = sidecar["parameters"].value("goal_test", std::string("pose"));
  if (!is_goal_test(in.goal_test))
    throw InputError("path sidecar: unknown parameters.goal_test \"" + in.goal_test + "\"");
  // A path without a sidecar (OMPL.app's shipped files) does not say what goal it was planned
  // for: its motion is judged, and its end against the problem's goal is a warning.
  if (!has_sidecar) in.goal_test = "none";
  if (!o.goal_test.empty()) {
    if (!is_replay_goal_test(o.goal_test))
      throw InputError("--goal-test " + o.goal_test + ": expected pose, disassembled or none");
    in.goal_test = o.goal_test;
  }
  // A strict plan replays strictly unless --no-strict says otherwise.
  if (o.strict && o.no_strict) throw InputError("--strict and --no-strict exclude each other");
  in.strict = o.strict;
  if (!o.strict && !o.no_strict && sidecar.contains("parameters") &&
      sidecar["parameters"].is_object() && sidecar["parameters"].contains("strict")) {
    const json& s = sidecar["parameters"]["strict"];
    if (!s.is_boolean()) throw InputError("path sidecar: parameters.strict must be true or false");
    in.strict = s.get<bool>();
  }
  // Last: every input error is found before the grids are built.
  in.prepared =
      std::make_shared<PreparedProblem>(prepare_problem(std::move(problem), in.setup, stop));
  return in;
}

}  // namespace cmg::sim
