// Exact point depth along a path: for each chosen pose of a path file, the planner's F(q) (grid
// and sample set) against the exact depth of dense surface points (planner/geometry/exact_depth.h).
// Tells a replay failure caused by the oracle (a contact the samples or the grid miss) from one
// caused by the piece depths' meaning (docs/replay.md, "FCL").
//
//   G_dense, the grid at the dense points, separates the two sources of error: the sample set
//   (F_planner - G_dense) and the grid (G_dense - F_exact).
// Usage: bench_path_depth PATH [--poses I ...] [--worst K] [--samples N]
//   PATH's sidecar names the problem and the set-up, as for `cmg replay`.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/exact_depth.h"
#include "planner/postprocess/exact_repair.h"
#include "sim/point_depth.h"
#include "sim/replay.h"

int main(int argc, char** argv) {
  using namespace cmg;
  std::string path_file;
  std::vector<int> poses;
  int worst = 10, samples = 200000, resolution = 0;
  double window = 0.0025, below = INFINITY, repair = 0.0;
  int lift = 0;
  bool replay_speed = false;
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
  app.add_option("--repair", repair,
                 "first run the planner's exact repair at this target (0.9: cmg plan's default) "
                 "on the path's poses and print its statistics; the depths below are then those "
                 "of the repaired poses")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--lift", lift,
                 "also lift each chosen pose by a compass search of this many exact depths "
                 "(lift_exact_depth), with the grid kept above -0.98 delta "
                 "and without that constraint, and print how high each gets")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--replay-depth-speed", replay_speed,
               "also time replay's exact point depth (sim/point_depth.h) at the chosen poses: "
               "branch and bound against the scan of every point, 1 thread each, and check "
               "that they agree");
  CLI11_PARSE(app, argc, argv);
  try {
    const nlohmann::json sidecar = read_sidecar(path_file);
    const std::filesystem::path problem_file = sidecar_problem_file(sidecar, path_file);
    SetupConfig setup = sim::setup_from_json(sidecar.value("setup", nlohmann::json()));
    setup.cache_dir = default_cache_dir();
    if (resolution > 0) setup.sdf.resolution = resolution;
    const PreparedProblem pp = prepare_problem(load_problem(problem_file), setup);
    const Path path = read_path(path_file, sidecar_path_frame(sidecar, pp.problem.path_frame));
    const Normalization& norm = pp.normalized.normalization;
    std::vector<Config> qs;
    std::vector<double> f;
    for (const Pose& p : path.poses) {
      qs.push_back(pose_to_config(norm.to_normalized(p)));
      f.push_back(pp.oracle->combined_clearance(config_to_isometry(qs.back())));
    }
    if (repair > 0) {
      ExactRepairConfig rc;
      rc.target = repair;
      rc.measure.area_samples = samples;
      const StateValidity sv(*pp.oracle);
      const ExactRepairStats rs = repair_exact_depth(pp, sv, qs, rc);
      std::printf(
          "# repair %.2f: %zu checked, %zu flagged, %zu repaired, %zu improved, %zu unconverged, "
          "%zu edges rejected, %d passes, worst %.5f -> %.5f, %.1f s\n",
          repair, rs.poses_checked, rs.flagged, rs.repaired, rs.improved, rs.unconverged,
          rs.edges_rejected, rs.passes, rs.worst_before, rs.worst_after, rs.seconds);
      f.resize(qs.size());  // the edge scan inserts poses
      for (std::size_t i = 0; i < qs.size(); ++i)
        f[i] = pp.oracle->combined_clearance(config_to_isometry(qs[i]));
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
      if (lift > 0) {
        const StateValidity sv(*pp.oracle);
        const double delta = pp.oracle->config().delta;
        for (const double floor : {-0.98 * delta, -double(INFINITY)}) {
          Config q = qs[i];
          const double d =
              lift_exact_depth(pp, sv, dense, q, e.depth, 0.0, lift, floor, 0.0, qs[i]);
          std::printf("      lift (grid floor %+.5f): exact %+.5f, grid %+.5f, moved %.5f\n", floor,
                      d, sv.clearance(q), sv.displacement(qs[i], q));
        }
      }
    }
    if (replay_speed) {
      using clock = std::chrono::steady_clock;
      const sim::PointDepth pd(pp.normalized.static_part, pp.normalized.moving_part,
                               {samples, 211});
      double t_bb = 0.0, t_scan = 0.0;
      int differ = 0;
      for (int i : poses) {
        const Eigen::Isometry3d x = config_to_isometry(qs[i]);
        const auto t0 = clock::now();
        const sim::PointDepthResult a = pd.at(x);
        const auto t1 = clock::now();
        const sim::PointDepthResult b = pd.brute_force(x, 1);
        const auto t2 = clock::now();
        t_bb += std::chrono::duration<double>(t1 - t0).count();
        t_scan += std::chrono::duration<double>(t2 - t1).count();
        differ += !(a.clearance == b.clearance && a.world == b.world);
      }
      const double n = std::max<std::size_t>(1, poses.size());
      std::printf(
          "# replay point depth over %zu poses, %zu points: branch and bound %.2f ms per pose, "
          "scan %.2f ms (%.1fx), %d results differ\n",
          poses.size(), pd.points(), 1e3 * t_bb / n, 1e3 * t_scan / n,
          t_scan / std::max(1e-12, t_bb), differ);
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
