// Loads a built-in puzzle's scene, prepares it as `cmg inspect` does (SDF grids, surface samples,
// clearance oracle) and prints the clearance F at its start pose, every digit of it.
//   start_clearance [SCENE] [SDF_RESOLUTION] [SAMPLES]
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>

#include "models/error.h"
#include "planner/geometry/problem_setup.h"
#include "planner/pipeline/plan_options.h"

int main(int argc, char** argv) {
  const std::string scene = argc > 1 ? argv[1] : std::string(CMG_SCENES_DIR) + "/ring_on_rod.json";
  cmg::SetupOptions options;
  if (argc > 2) options.config.sdf.resolution = std::stoi(argv[2]);
  if (argc > 3) options.config.samples = std::stoi(argv[3]);
  options.no_cache = true;
  try {
    cmg::PreparedProblem prepared =
        cmg::prepare_problem(cmg::load_problem(scene), cmg::resolve(options));
    const double f = prepared.oracle->clearance(prepared.normalized.start.isometry());
    // nlohmann's shortest round-trip digits: the text `cmg inspect --json` prints for the same F.
    std::printf("%s start F = %s\n", prepared.problem.name.c_str(),
                nlohmann::json(f).dump().c_str());
  } catch (const cmg::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
