#pragma once
// A strict plan of a tight generated puzzle, shared by the strict plan and replay tests.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "models/path.h"

namespace cmg::test {

/// peg_in_hole with this clearance (input units, about normalized): 0.006 on each side, one grid
/// cell at the default resolution (the grid reads 0.004 at the start, the auto margin is 0.0023).
/// At 0.004 the grid reads 0.002 there, below that margin: the start is refused.
inline constexpr double kTightPegClearance = 0.006;

struct StrictPlan {
  std::filesystem::path problem, path_file;
  int exit_code = -1;
  nlohmann::json report;
  std::string log;
};

inline std::string read_text(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// `cmg` with `args`, its stdout and stderr into `log`: the exit code.
inline int run_cmg_logged(const std::string& args, const std::filesystem::path& log) {
  const int status =
      std::system((std::string(CMG_EXE) + " " + args + " > " + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Writes the tight peg scene into `dir` and plans it with `cmg plan --strict` (seed 1) and
/// `extra` options.
inline StrictPlan plan_tight_peg(const std::filesystem::path& dir, const std::string& extra = "") {
  StrictPlan p;
  p.problem = dir / "tight_peg.json";
  std::ofstream(p.problem) << nlohmann::json{{"name", "tight_peg"},
                                             {"puzzle",
                                              {{"type", "peg_in_hole"},
                                               {"parameters",
                                                {{"clearance", kTightPegClearance}}}}}}
                                  .dump();
  const auto log = dir / "plan.log";
  p.exit_code =
      run_cmg_logged("plan " + p.problem.string() + " --strict --seed 1 --threads 2 --out " +
                         dir.string() + " --no-cache --time-limit 120" + extra,
                     log);
  p.log = read_text(log);
  p.path_file = dir / "tight_peg.path";
  if (std::filesystem::exists(sidecar_file(p.path_file)))
    p.report = nlohmann::json::parse(read_text(sidecar_file(p.path_file)));
  return p;
}

}  // namespace cmg::test
