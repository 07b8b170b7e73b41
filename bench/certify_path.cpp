// The strict certificate of a path file (planner/postprocess/path_certifier.h) and, at its poses,
// the planner's clearance F (grid and samples, no offset) against the FCL mesh distance: how far
// the grid reads above the true clearance where the parts are close (what strict mode's margin must
// cover, docs/planner.md "Strict mode").
// Usage: bench_certify PROBLEM PATH [--resolution R] [--threads N]
//   PATH: `x y z qx qy qz qw` per line in PROBLEM's input units and path frame (for an OMPL.app
//   .cfg, OMPL.app's state: the mesh shifted by its vertex mean).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"
#include "planner/postprocess/path_certifier.h"

int main(int argc, char** argv) {
  using namespace cmg;
  std::string problem_file, path_file;
  CertifierConfig cc;
  double near = 0.05;
  int sdf_resolution = 240;
  CLI::App app{"Strict FCL certificate of a path, and grid clearance against FCL distance"};
  app.add_option("problem", problem_file, "instance.json, scene or OMPL.app .cfg file")->required();
  app.add_option("path", path_file, "path file (input units)")->required();
  app.add_option("--resolution", cc.resolution, "certifier's discrete step (normalized)")
      ->capture_default_str();
  app.add_option("--threads", cc.threads, "0: all cores")->capture_default_str();
  app.add_option("--near", near, "grid-vs-FCL statistics over poses with FCL distance below this")
      ->capture_default_str();
  app.add_option("--sdf-resolution", sdf_resolution, "grid nodes along the longest axis")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    SetupConfig setup;
    setup.cache_dir = default_cache_dir();
    setup.sdf.resolution = sdf_resolution;
    setup.sdf.threads = cc.threads;
    const PreparedProblem pp = prepare_problem(load_problem(problem_file), setup);
    const Normalization& norm = pp.normalized.normalization;
    const Path path = read_path(path_file, pp.problem.path_frame);
    std::vector<Pose> poses;
    for (const Pose& p : path.poses) poses.push_back(norm.to_normalized(p));
    const PathCertifier certifier(pp.normalized.static_part, pp.normalized.moving_part,
                                  norm.to_moving_normalized(path.frame.offset));
    const CertificationReport r = certifier.certify(poses, cc);
    std::printf("%s\n", to_json(r, norm.scale).dump(2).c_str());
    // Grid clearance at the poses against the true distance.
    double worst_over = -INFINITY, min_f = INFINITY;
    int close = 0, worst_pose = -1;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Eigen::Isometry3d iso = poses[i].isometry();
      const double f = pp.oracle->combined_clearance(iso);
      const double d = certifier.collides(iso) ? 0.0 : certifier.distance(iso);
      min_f = std::min(min_f, f);
      if (d >= near) continue;
      ++close;
      if (f - d > worst_over) {
        worst_over = f - d;
        worst_pose = static_cast<int>(i);
      }
    }
    std::printf(
        "grid: spacing %.5f (static) %.5f (moving); scale %.6g normalized per input unit\n"
        "poses: %zu, min F %.5f normalized; of %d with FCL distance < %.3g, F - distance at most "
        "%.5f (pose %d)\n",
        pp.static_sdf->spacing(), pp.moving_sdf ? pp.moving_sdf->spacing() : 0.0, norm.scale,
        poses.size(), min_f, close, near, worst_over, worst_pose);
    return r.certified ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
