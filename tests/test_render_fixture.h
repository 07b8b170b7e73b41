#pragma once
// Shared by the render tests: the peg-in-hole scene prepared at a small SDF resolution, a
// collision-free hand-made path (pull out, swing sideways while turning, go to the goal), and
// what the tests measure in pictures.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <filesystem>

#include "models/path.h"
#include "planner/geometry/problem_setup.h"
#include "render/image.h"

namespace cmg::test {

/// Prepared once per process (SDF resolution 64, 2000 samples, no cache).
const PreparedProblem& render_problem();
/// The path in input units: start, pulled out, sideways and turned 30 degrees, goal.
Path render_path();
/// Writes render_path() and its sidecar (docs/formats.md) into `dir`; returns the path file.
std::filesystem::path write_render_path(const std::filesystem::path& dir);

/// Pixels near `rgba`'s hue and clearly saturated.
bool has_colour(const std::uint8_t* pixel, const std::array<float, 4>& rgba);

struct Blob {
  std::size_t count = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::AlignedBox2d box;  ///< pixel edges of the pixels found
};

/// Pixels of `rgba` in the w x h panel at (x0, y0), in panel coordinates.
Blob find_colour(const RgbImage& img, int x0, int y0, int w, int h,
                 const std::array<float, 4>& rgba);

/// Box (pixel edges, panel coordinates) of the pixels of the w x h panel at (x0, y0) that differ
/// from `background` by more than `tolerance` in some channel: what the parts cover.
Eigen::AlignedBox2d parts_box(const RgbImage& img, int x0, int y0, int w, int h,
                              const std::array<std::uint8_t, 3>& background, int tolerance = 24);

}  // namespace cmg::test
