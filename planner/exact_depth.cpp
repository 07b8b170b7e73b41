#include "planner/exact_depth.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "models/surface_sampler.h"
#include "planner/sdf_grid.h"

namespace cmg {

DensePoints dense_points(const PreparedProblem& pp, int area_samples) {
  DensePoints d;
  d.area_samples = area_samples;
  auto add = [area_samples](const Mesh& m, std::uint64_t seed, std::vector<Eigen::Vector3d>& out) {
    const SurfaceSamples s = sample_surface(m, area_samples, seed);
    for (const auto& p : s.points) out.push_back(p.cast<double>());
    for (const auto& v : m.vertices) out.push_back(v);
  };
  // Seeds away from the planner's sample seeds (1 and 2), so these are different points.
  add(pp.normalized.moving_part, 101, d.moving);
  add(pp.normalized.static_part, 102, d.fixed);
  return d;
}

namespace {

// Exact unsigned distances of `points` (in the other mesh's frame) to `other`, over only the
// triangles whose boxes come within `reach` of the points' box; a distance above `reach` is
// redone over every triangle, so every result is exact.
std::vector<double> local_distances(const Mesh& other, const std::vector<Eigen::Vector3d>& points,
                                    double reach) {
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  box.min().array() -= reach;
  box.max().array() += reach;
  std::vector<const Eigen::Vector3i*> near;
  for (const auto& t : other.triangles) {
    Eigen::AlignedBox3d tb;
    for (int k = 0; k < 3; ++k) tb.extend(other.vertices[t[k]]);
    if (tb.intersects(box)) near.push_back(&t);
  }
  std::vector<double> u(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    u[i] = INFINITY;
    for (const Eigen::Vector3i* t : near)
      u[i] =
          std::min(u[i], point_triangle_distance(points[i], other.vertices[(*t)[0]],
                                                 other.vertices[(*t)[1]], other.vertices[(*t)[2]]));
    if (!(u[i] <= reach)) u[i] = brute_force_distance(other, points[i]);
  }
  return u;
}

}  // namespace

ExactDepth exact_depth(const PreparedProblem& pp, const DensePoints& d, const Config& q,
                       double window) {
  const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
  std::vector<float> gm(d.moving.size()), gf(d.fixed.size());
  float lowest = INFINITY;
  for (std::size_t i = 0; i < d.moving.size(); ++i)
    lowest = std::min(lowest, gm[i] = pp.static_sdf->value((t * d.moving[i]).cast<float>()));
  if (pp.moving_sdf)
    for (std::size_t i = 0; i < d.fixed.size(); ++i)
      lowest = std::min(lowest, gf[i] = pp.moving_sdf->value((inv * d.fixed[i]).cast<float>()));
  ExactDepth best;
  best.depth = INFINITY;
  best.grid_dense = lowest;
  const float limit = lowest + static_cast<float>(window);
  // One side: the window's points in the other mesh's frame; unsigned distances first, then
  // signs (winding numbers, the costly part) from the farthest point down, so that usually only
  // the deepest inside point needs one.
  auto side = [&](const Mesh& other, const std::vector<Eigen::Vector3d>& pts,
                  const std::vector<float>& g, const Eigen::Isometry3d& to_other,
                  const Eigen::Isometry3d& to_world, bool moving) {
    std::vector<Eigen::Vector3d> local;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (g[i] < limit) {
        local.push_back(to_other * pts[i]);
        index.push_back(i);
      }
    if (local.empty()) return;
    const double reach = std::max(0.02, 2.0 * (std::abs(lowest) + window));
    const std::vector<double> u = local_distances(other, local, reach);
    std::vector<std::size_t> order(local.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return u[a] > u[b]; });
    if (lowest <= 0.0f)  // in contact by the grid: look for the deepest inside point
      for (std::size_t k : order)
        if (winding_number(other, local[k]) > 0.5) {
          if (-u[k] < best.depth) best = {-u[k], moving, index[k], to_world * local[k], lowest};
          break;  // sorted by u: no deeper inside point follows
        }
    // No inside point: the smallest distance is the clearance (signs of the rest are not needed
    // once one inside point exists, since any inside point beats every outside one).
    if (best.depth > 0) {
      double smallest = INFINITY;
      std::size_t sk = 0;
      for (std::size_t k = 0; k < local.size(); ++k)
        if (u[k] < smallest) {
          smallest = u[k];
          sk = k;
        }
      if (smallest < best.depth && winding_number(other, local[sk]) <= 0.5)
        best = {smallest, moving, index[sk], to_world * local[sk], lowest};
    }
  };
  side(pp.normalized.static_part, d.moving, gm, t, Eigen::Isometry3d::Identity(), true);
  if (pp.moving_sdf) side(pp.normalized.moving_part, d.fixed, gf, inv, t, false);
  return best;
}

ExactPathCheck exact_path_check(const PreparedProblem& pp, const std::vector<Pose>& poses,
                                const ExactPathConfig& config, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  ExactPathCheck r;
  if (config.area_samples <= 0 || poses.empty()) return r;
  const double threshold = -config.check_below * pp.oracle->config().delta;
  std::vector<std::size_t> todo;
  std::vector<double> f(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    f[i] = pp.oracle->combined_clearance(poses[i].isometry());
    if (f[i] < threshold) todo.push_back(i);
  }
  if (!todo.empty()) {
    const DensePoints dense = dense_points(pp, config.area_samples);
    std::vector<double> depth(todo.size());
    const int n = static_cast<int>(todo.size());
#pragma omp parallel for schedule(dynamic) \
    num_threads(threads > 0 ? threads : omp_get_max_threads())
    for (int k = 0; k < n; ++k)
      depth[k] = exact_depth(pp, dense, pose_to_config(poses[todo[k]])).depth;
    for (std::size_t k = 0; k < todo.size(); ++k) {
      if (depth[k] < r.min_depth) {
        r.min_depth = depth[k];
        r.worst_pose = todo[k];
      }
      r.max_grid_excess = std::max(r.max_grid_excess, f[todo[k]] - depth[k]);
    }
  }
  r.poses_checked = todo.size();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace cmg
