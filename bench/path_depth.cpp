// Exact point depth along a path: for each chosen pose of a path file, the planner's F(q) (grid
// and sample set) against the exact depth of dense surface points (planner/exact_depth.h). Tells a
// replay failure caused by the oracle (a contact the samples or the grid miss) from one caused by
// the piece depths' meaning (docs/replay.md, "FCL").
//
//   G_dense, the grid at the dense points, separates the two sources of error: the sample set
//   (F_planner - G_dense) and the grid (G_dense - F_exact).
// Usage: bench_path_depth PATH [--poses I ...] [--worst K] [--samples N]
//   PATH's sidecar names the problem and the set-up, as for `cmg replay`.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <numeric>

#include "models/path.h"
#include "models/problem.h"
#include "planner/exact_depth.h"
#include "sim/replay.h"

int main(int argc, char** argv) {
  using namespace cmg;
  std::string path_file;
  std::vector<int> poses;
  int worst = 10, samples = 200000, resolution = 0;
  double window = 0.0025, below = INFINITY;
  CLI::App app{"Planner clearance vs exact point depth along a path"};
  app.add_option("path", path_file, "path file with its sidecar")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--poses", poses, "path pose indices to check (default: the --worst ones)");
  app.add_option("--worst", worst, "check the K poses with the lowest planner clearance")
      ->capture_default_str();
  app.add_option("--below", below,
                 "with --worst: only poses whose planner clearance is below this (deep contact)");
  app.add_option("--sdf-resolution", resolution,
                 "grid nodes along the longest axis (0: the sidecar's)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--samples", samples, "area samples per part (plus every vertex)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--window", window,
                 "exact distances only for points within this of the grid minimum")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    const Path path = read_path(path_file);
    const nlohmann::json sidecar = read_sidecar(path_file);
    const std::filesystem::path problem_file = sidecar_problem_file(sidecar, path_file);
    SetupConfig setup = sim::setup_from_json(sidecar.value("setup", nlohmann::json()));
    setup.cache_dir = default_cache_dir();
    if (resolution > 0) setup.sdf.resolution = resolution;
    const PreparedProblem pp = prepare_problem(load_problem(problem_file), setup);
    const Normalization& norm = pp.normalized.normalization;
    std::vector<Config> qs;
    std::vector<double> f;
    for (const Pose& p : path.poses) {
      qs.push_back(pose_to_config(norm.to_normalized(p)));
      f.push_back(pp.oracle->combined_clearance(config_to_isometry(qs.back())));
    }
    if (poses.empty()) {
      std::vector<int> order(qs.size());
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](int a, int b) { return f[a] < f[b]; });
      order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(worst)));
      order.erase(
          std::remove_if(order.begin(), order.end(), [&](int i) { return !(f[i] < below); }),
          order.end());
      std::sort(order.begin(), order.end());
      poses = order;
    }
    const DensePoints dense = dense_points(pp, samples);
    std::printf("# %s: %zu poses, delta %.4f, %d area samples per part + vertices\n",
                path_file.c_str(), qs.size(), pp.oracle->config().delta, samples);
    std::printf(
        "# pose F_planner G_dense F_exact exact-F deepest_point (part, area|vertex, index, "
        "world)\n");
    double lowest = INFINITY, lowest_planner = INFINITY, optimism = 0.0;
    int optimism_pose = -1;
    for (int i : poses) {
      if (i < 0 || i >= static_cast<int>(qs.size())) {
        std::fprintf(stderr, "error: pose %d out of range (0..%zu)\n", i, qs.size() - 1);
        return 2;
      }
      const ExactDepth e = exact_depth(pp, dense, qs[i], window);
      lowest = std::min(lowest, e.depth);
      lowest_planner = std::min(lowest_planner, f[i]);
      if (f[i] - e.depth > optimism) {
        optimism = f[i] - e.depth;
        optimism_pose = i;
      }
      const bool vertex = e.vertex(dense);
      std::printf("%5d %+.5f %+.5f %+.5f %+.5f %s %s %zu (%+.4f %+.4f %+.4f)\n", i, f[i],
                  e.grid_dense, e.depth, e.depth - f[i], e.moving_point ? "moving" : "static",
                  vertex ? "vertex" : "area", vertex ? e.index - dense.area_samples : e.index,
                  e.world.x(), e.world.y(), e.world.z());
    }
    std::printf(
        "# summary: planner min F %.5f, exact min %.5f (%s delta), planner above exact by up "
        "to %.5f (pose %d)\n",
        lowest_planner, lowest, lowest > -pp.oracle->config().delta ? "within" : "BEYOND", optimism,
        optimism_pose);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
