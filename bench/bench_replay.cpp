// bench_replay: what proving a path costs and how faithful the convex pieces are.
//  1. Decomposition of both parts of every instance in a dataset folder (read in place):
//     pieces, bulge beyond the true surface, missed surface, time.
//  2. Throughput on a 1,000-pose path (the ring threaded along the bent rod, at clearance c
//     the whole way): MuJoCo kinematic poses/s, FCL checks/s, SDF queries/s, the wall time of
//     the full cross-check, and dynamic steps/s.
//  3. Optional: replays of planner paths (*.path with sidecars) and their agreement statistics.
// Usage: bench_replay [--datasets DIR] [--paths FILE...] [--json OUT] [--threads N]
#include <omp.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>

#include "models/atomic_file.h"
#include "models/problem.h"
#include "sim/replay.h"

using namespace cmg;
using nlohmann::json;

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

json decomposition_table(const std::filesystem::path& root) {
  json rows = json::array();
  std::vector<std::filesystem::path> dirs;
  for (const auto& e : std::filesystem::directory_iterator(root))
    if (std::filesystem::exists(e.path() / "instance.json")) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  std::printf("\n## Decomposition (max_bulge target %.4g normalized)\n\n", 0.001);
  std::printf(
      "| instance | part | triangles | pieces | max vertices | bulge (norm.) | bulge (input) "
      "| missed area | unresolved | seconds |\n|---|---|---|---|---|---|---|---|---|---|\n");
  const sim::DecompositionConfig c;
  for (const auto& dir : dirs) {
    const Problem p = load_problem(dir / "instance.json");
    const NormalizedProblem n = normalize(p);
    for (const auto* part : {"static", "moving"}) {
      const Mesh& m = std::strcmp(part, "static") == 0 ? n.static_part : n.moving_part;
      const auto t0 = std::chrono::steady_clock::now();
      sim::Decomposition d = sim::decompose(m, c);
      sim::measure_fidelity(m, d, c);
      const double s = since(t0);
      const auto& f = d.fidelity;
      std::printf("| %s | %s | %zu | %d | %d | %.2e | %.2e | %.1e | %d | %.1f |\n",
                  dir.filename().c_str(), part, m.triangles.size(), f.pieces, f.max_piece_vertices,
                  f.max_bulge, f.max_bulge / n.normalization.scale, f.missed_area_fraction,
                  f.unresolved_pieces, s);
      std::fflush(stdout);
      json row = sim::to_json(f, 1.0 / n.normalization.scale);
      row["instance"] = dir.filename().string();
      row["part"] = part;
      row["triangles"] = m.triangles.size();
      row["total_seconds"] = s;
      rows.push_back(row);
    }
  }
  return rows;
}

// The ring's clearance-c path along the bent rod and off its end (tests/test_sim_replay.cpp).
Path ring_path(const Problem& p) {
  auto pose = [](double x, double y, double angle) {
    Pose q;
    q.position = {x, y, 0};
    q.orientation = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ());
    return q;
  };
  Path path;
  path.poses.push_back(p.start);
  const double R = 0.5, A = 100 * M_PI / 180;
  for (int i = 0; i <= 50; ++i) {
    const double t = A * i / 50;
    path.poses.push_back(pose(0.8 + R * std::sin(t), R - R * std::cos(t), t));
  }
  const Eigen::Vector3d end = path.poses.back().position;
  const Eigen::Vector3d tangent(std::cos(A), std::sin(A), 0);
  path.poses.push_back(pose(end.x() + 0.6 * tangent.x(), end.y() + 0.6 * tangent.y(), A));
  path.poses.push_back(pose(end.x() + 1.1 * tangent.x(), end.y() + 1.1 * tangent.y(), A));
  path.poses.push_back(p.goal);
  return path;
}

json throughput(const std::string& scene, int threads) {
  SetupConfig setup;
  setup.cache_dir = default_cache_dir();
  const PreparedProblem p = prepare_problem(load_problem(scene), setup);
  const Path path = ring_path(p.problem);
  sim::ReplayConfig c;
  c.cache_dir = default_cache_dir();
  c.threads = threads;
  // Find the densification step that gives 1,000 poses (the path is ~2.3 units + 100 degrees).
  double lo = 1e-4, hi = 0.05;
  for (int i = 0; i < 40; ++i) {
    c.max_step = c.max_rotation = std::sqrt(lo * hi);
    const std::size_t n = sim::poses_to_check(p, path, c).size();
    (n > 1000 ? lo : hi) = c.max_step;
  }
  c.max_step = c.max_rotation = hi;
  sim::replay_path(p, path, c);  // warm: decomposition cached
  const auto t0 = std::chrono::steady_clock::now();
  sim::ReplayReport r = sim::replay_path(p, path, c);
  const double wall = since(t0);
  c.dynamic = true;
  c.threads = 1;
  sim::ReplayReport d = sim::replay_path(p, path, c);
  const double n = static_cast<double>(r.poses.size());
  json j = {{"poses", r.poses.size()},
            {"threads", threads},
            {"verdict", r.verdict},
            {"wall_seconds_total", wall},
            {"wall_seconds_checks", r.kinematic_seconds},
            {"mujoco_poses_per_cpu_second", n / r.mujoco_seconds},
            {"fcl_checks_per_cpu_second", n / r.fcl_seconds},
            {"sdf_queries_per_cpu_second", n / r.sdf_seconds},
            {"mean_mujoco_contacts",
             std::accumulate(r.poses.begin(), r.poses.end(), 0.0,
                             [](double s, const sim::PoseCheck& q) { return s + q.contacts; }) /
                 n},
            {"dynamic_steps", d.dynamic.steps},
            {"dynamic_seconds", d.dynamic.seconds},
            {"dynamic_steps_per_second", d.dynamic.steps / d.dynamic.seconds},
            {"dynamic_max_tracking", d.dynamic.max_tracking_translation},
            {"agreement", sim::to_json(r)["agreement"]}};
  std::printf("\n## Throughput: ring_on_rod, %zu poses along the bent rod and off its end\n\n",
              r.poses.size());
  std::printf("| measure | value |\n|---|---|\n");
  std::printf("| full cross-check (SDF + MuJoCo + FCL), wall, %d threads | %.2f s |\n",
              threads > 0 ? threads : omp_get_max_threads(), r.kinematic_seconds);
  std::printf("| whole replay incl. model build, wall | %.2f s |\n", wall);
  std::printf("| MuJoCo kinematic poses / CPU s | %.0f (%.0f contacts per pose) |\n",
              n / r.mujoco_seconds, j["mean_mujoco_contacts"].get<double>());
  std::printf("| FCL checks / CPU s | %.0f |\n", n / r.fcl_seconds);
  std::printf("| SDF queries / CPU s | %.0f |\n", n / r.sdf_seconds);
  std::printf("| dynamic steps / s (1 thread) | %.0f (%ld steps) |\n",
              d.dynamic.steps / d.dynamic.seconds, d.dynamic.steps);
  std::printf("| verdict kinematic / dynamic | %s / %s |\n", r.verdict.c_str(), d.verdict.c_str());
  return j;
}

json replay_paths(const std::vector<std::string>& files, int threads) {
  json rows = json::array();
  if (files.empty()) return rows;
  std::printf(
      "\n## Planner paths\n\n| path | poses | verdict | max pen. SDF / FCL / MuJoCo "
      "| sdf-fcl max diff | mujoco-fcl max diff | disagreements | seconds |\n"
      "|---|---|---|---|---|---|---|---|\n");
  for (const auto& f : files) {
    const json sidecar = read_sidecar(f);
    SetupConfig setup = sim::setup_from_json(sidecar.value("setup", json()));
    setup.cache_dir = default_cache_dir();
    const PreparedProblem p =
        prepare_problem(load_problem(sidecar_problem_file(sidecar, f)), setup);
    sim::ReplayConfig c;
    c.cache_dir = default_cache_dir();
    c.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    const sim::ReplayReport r =
        sim::replay_path(p, read_path(f, sidecar_path_frame(sidecar, p.problem.path_frame)), c);
    const double s = since(t0);
    std::printf("| %s | %zu | %s | %.2g / %.2g / %.2g | %.2g | %.2g | %d | %.1f |\n",
                p.problem.name.c_str(), r.poses.size(), r.verdict.c_str(), r.max_penetration_sdf,
                r.max_penetration_fcl, r.max_penetration_mujoco, r.agreement[0].max_abs,
                r.agreement[1].max_abs, r.disagreements, s);
    std::fflush(stdout);
    json j = sim::to_json(r);
    j.erase("poses");
    j["path_file"] = f;
    j["seconds"] = s;
    rows.push_back(j);
  }
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  std::string datasets = "/work/shared/datasets/rotational", out;
  std::vector<std::string> paths;
  int threads = 0;
  bool skip_decomposition = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--datasets" && i + 1 < argc)
      datasets = argv[++i];
    else if (a == "--json" && i + 1 < argc)
      out = argv[++i];
    else if (a == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (a == "--no-decomposition")
      skip_decomposition = true;
    else if (a == "--paths") {
      while (i + 1 < argc && argv[i + 1][0] != '-') paths.push_back(argv[++i]);
    } else {
      std::cerr << "usage: bench_replay [--datasets DIR] [--no-decomposition] [--paths FILE...] "
                   "[--json OUT] [--threads N]\n";
      return 2;
    }
  }
  try {
    json result;
    if (!skip_decomposition && std::filesystem::exists(datasets))
      result["decomposition"] = decomposition_table(datasets);
    result["throughput"] =
        throughput(std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json", threads);
    result["paths"] = replay_paths(paths, threads);
    if (!out.empty()) write_file_atomic(out, result.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "bench_replay: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
