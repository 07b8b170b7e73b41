#pragma once
// Shared by the render tests: the peg-in-hole scene prepared at a small SDF resolution and a
// collision-free hand-made path (pull out, swing sideways while turning, go to the goal).
#include <filesystem>

#include "models/path.h"
#include "planner/problem_setup.h"

namespace cmg::test {

/// Prepared once per process (SDF resolution 64, 2000 samples, no cache).
const PreparedProblem& render_problem();
/// The path in input units: start, pulled out, sideways and turned 30 degrees, goal.
Path render_path();
/// Writes render_path() and its sidecar (docs/formats.md) into `dir`; returns the path file.
std::filesystem::path write_render_path(const std::filesystem::path& dir);

}  // namespace cmg::test
