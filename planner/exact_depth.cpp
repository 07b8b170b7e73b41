#include "planner/exact_depth.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "models/surface_sampler.h"
#include "planner/sdf_grid.h"

namespace cmg {

TriangleBuckets::TriangleBuckets(const Mesh& mesh, double reach_) : reach(reach_) {
  Eigen::AlignedBox3d all;
  for (const auto& v : mesh.vertices) all.extend(v);
  if (all.isEmpty()) return;
  cell = std::max(2.0 * reach, all.sizes().maxCoeff() / 64.0);
  origin = all.min().array() - reach;
  const Eigen::Vector3d span = all.sizes().array() + 2.0 * reach;
  for (int a = 0; a < 3; ++a) dims[a] = std::max(1, static_cast<int>(std::ceil(span[a] / cell)));
  auto cell_range = [&](const Eigen::AlignedBox3d& b, Eigen::Vector3i& lo, Eigen::Vector3i& hi) {
    for (int a = 0; a < 3; ++a) {
      lo[a] =
          std::clamp(static_cast<int>(std::floor((b.min()[a] - origin[a]) / cell)), 0, dims[a] - 1);
      hi[a] =
          std::clamp(static_cast<int>(std::floor((b.max()[a] - origin[a]) / cell)), 0, dims[a] - 1);
    }
  };
  const std::size_t cells = static_cast<std::size_t>(dims.x()) * dims.y() * dims.z();
  offsets.assign(cells + 1, 0);
  std::vector<Eigen::AlignedBox3d> boxes(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) boxes[t].extend(mesh.vertices[mesh.triangles[t][k]]);
    boxes[t].min().array() -= reach;
    boxes[t].max().array() += reach;
  }
  // Two passes: count per cell, then fill (CSR).
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    if (pass == 1) {
      for (std::size_t c = 0; c < cells; ++c) offsets[c + 1] += offsets[c];
      triangles.resize(offsets[cells]);
      fill.assign(offsets.begin(), offsets.end() - 1);
    }
    for (std::size_t t = 0; t < boxes.size(); ++t) {
      Eigen::Vector3i lo, hi;
      cell_range(boxes[t], lo, hi);
      for (int z = lo.z(); z <= hi.z(); ++z)
        for (int y = lo.y(); y <= hi.y(); ++y)
          for (int x = lo.x(); x <= hi.x(); ++x) {
            const std::size_t c = (static_cast<std::size_t>(z) * dims.y() + y) * dims.x() + x;
            if (pass == 0)
              ++offsets[c + 1];
            else
              triangles[fill[c]++] = static_cast<std::uint32_t>(t);
          }
    }
  }
}

const std::uint32_t* TriangleBuckets::near(const Eigen::Vector3d& p, std::size_t& count) const {
  count = 0;
  if (!(cell > 0)) return nullptr;
  int i[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - origin[a]) / cell);
    if (!(f >= 0 && f < dims[a]))
      return nullptr;  // outside: farther than reach from every triangle
    i[a] = static_cast<int>(f);
  }
  const std::size_t c = (static_cast<std::size_t>(i[2]) * dims.y() + i[1]) * dims.x() + i[0];
  count = offsets[c + 1] - offsets[c];
  return triangles.data() + offsets[c];
}

DensePoints dense_points(const PreparedProblem& pp, int area_samples, std::uint64_t seed) {
  DensePoints d;
  d.area_samples = area_samples;
  auto add = [area_samples](const Mesh& m, std::uint64_t seed, std::vector<Eigen::Vector3d>& out) {
    const SurfaceSamples s = sample_surface(m, area_samples, seed);
    for (const auto& p : s.points) out.push_back(p.cast<double>());
    for (const auto& v : m.vertices) out.push_back(v);
  };
  // Seeds away from the planner's sample seeds (1 and 2), so these are different points.
  add(pp.normalized.moving_part, seed, d.moving);
  add(pp.normalized.static_part, seed + 1, d.fixed);
  d.static_buckets = TriangleBuckets(pp.normalized.static_part, 0.02);
  d.moving_buckets = TriangleBuckets(pp.normalized.moving_part, 0.02);
  return d;
}

namespace {

// Exact unsigned distances of `points` (in the other mesh's frame) to `other`: over the triangles
// bucketed with the point when `reach` is within the buckets' own, else over those whose boxes
// come within `reach` of the points' box; a distance above `reach` is redone over every triangle,
// so every result is exact.
std::vector<double> local_distances(const Mesh& other, const TriangleBuckets& buckets,
                                    const std::vector<Eigen::Vector3d>& points, double reach) {
  auto distance = [&](const Eigen::Vector3d& p, std::uint32_t t) {
    const Eigen::Vector3i& tri = other.triangles[t];
    return point_triangle_distance(p, other.vertices[tri[0]], other.vertices[tri[1]],
                                   other.vertices[tri[2]]);
  };
  std::vector<double> u(points.size(), INFINITY);
  if (reach <= buckets.reach) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      std::size_t n = 0;
      const std::uint32_t* list = buckets.near(points[i], n);
      for (std::size_t k = 0; k < n; ++k) u[i] = std::min(u[i], distance(points[i], list[k]));
      if (!(u[i] <= reach)) u[i] = brute_force_distance(other, points[i]);
    }
    return u;
  }
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  box.min().array() -= reach;
  box.max().array() += reach;
  std::vector<std::uint32_t> near;
  for (std::size_t t = 0; t < other.triangles.size(); ++t) {
    Eigen::AlignedBox3d tb;
    for (int k = 0; k < 3; ++k) tb.extend(other.vertices[other.triangles[t][k]]);
    if (tb.intersects(box)) near.push_back(static_cast<std::uint32_t>(t));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::uint32_t t : near) u[i] = std::min(u[i], distance(points[i], t));
    if (!(u[i] <= reach)) u[i] = brute_force_distance(other, points[i]);
  }
  return u;
}

// Whether a point at exact unsigned distance u from `mesh`, where the grid reads `grid`, is inside.
// An inside point reads -u and an outside one +u, each up to the grid's error; while that error is
// below `window` (the premise of exact_depth's candidates) both can hold only when u <= window, so
// beyond it a reading within the window of one of them settles the sign. Otherwise, and whenever
// the reading fits neither, the winding number decides (the costly part: every triangle).
bool point_inside(const Mesh& mesh, const Eigen::Vector3d& p, double u, float grid, double window) {
  if (u > window) {
    if (std::abs(grid + u) <= window) return true;
    if (std::abs(grid - u) <= window) return false;
  }
  return winding_number(mesh, p) > 0.5;
}

// The grid's values at `pts` carried into its frame by `to_grid`.
std::vector<float> grid_values(const SdfGrid& grid, const std::vector<Eigen::Vector3d>& pts,
                               const Eigen::Isometry3d& to_grid) {
  std::vector<float> g(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) g[i] = grid.value((to_grid * pts[i]).cast<float>());
  return g;
}

// A dense point the grid puts below a limit, in the other mesh's frame, with its exact unsigned
// distance to that mesh.
struct Candidate {
  double u;
  float grid;
  bool moving;
  std::size_t index;
  Eigen::Vector3d local;
};

// Appends the points of `pts` whose grid value (`grid`) is below `limit` as candidates.
void append_candidates(const Mesh& other, const TriangleBuckets& buckets,
                       const std::vector<Eigen::Vector3d>& pts, const std::vector<float>& grid,
                       const Eigen::Isometry3d& to_other, float limit, double reach, bool moving,
                       std::vector<Candidate>& out) {
  std::vector<Eigen::Vector3d> local;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (grid[i] < limit) {
      local.push_back(to_other * pts[i]);
      index.push_back(i);
    }
  if (local.empty()) return;
  const std::vector<double> u = local_distances(other, buckets, local, reach);
  for (std::size_t k = 0; k < local.size(); ++k)
    out.push_back({u[k], grid[index[k]], moving, index[k], local[k]});
}

}  // namespace

ExactDepth exact_depth(const PreparedProblem& pp, const DensePoints& d, const Config& q,
                       double window) {
  const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
  const std::vector<float> gm = grid_values(*pp.static_sdf, d.moving, t);
  const std::vector<float> gf =
      pp.moving_sdf ? grid_values(*pp.moving_sdf, d.fixed, inv) : std::vector<float>();
  float lowest = INFINITY;
  for (float g : gm) lowest = std::min(lowest, g);
  for (float g : gf) lowest = std::min(lowest, g);
  ExactDepth best;
  best.depth = INFINITY;
  best.grid_dense = lowest;
  // Candidates of both parts (the window's points), then signs from the farthest candidate down:
  // the first inside one is the deepest point.
  const float limit = lowest + static_cast<float>(window);
  const double reach = std::max(0.02, 2.0 * (std::abs(lowest) + window));
  std::vector<Candidate> all;
  append_candidates(pp.normalized.static_part, d.static_buckets, d.moving, gm, t, limit, reach,
                    true, all);
  if (pp.moving_sdf)
    append_candidates(pp.normalized.moving_part, d.moving_buckets, d.fixed, gf, inv, limit, reach,
                      false, all);
  if (all.empty()) return best;
  auto inside = [&](const Candidate& c) {
    return point_inside(c.moving ? pp.normalized.static_part : pp.normalized.moving_part, c.local,
                        c.u, c.grid, window);
  };
  auto world = [&](const Candidate& c) {
    return c.moving ? c.local : Eigen::Vector3d(t * c.local);
  };
  std::sort(all.begin(), all.end(),
            [](const Candidate& a, const Candidate& b) { return a.u > b.u; });
  if (lowest <= 0.0f)  // in contact by the grid: look for the deepest inside point
    for (const Candidate& c : all)
      if (inside(c)) {
        best = {-c.u, c.moving, c.index, world(c), lowest};
        return best;
      }
  // No inside point: the smallest distance is the clearance.
  const Candidate& nearest = all.back();
  if (!inside(nearest)) best = {nearest.u, nearest.moving, nearest.index, world(nearest), lowest};
  return best;
}

std::vector<ExactContact> exact_contacts(const PreparedProblem& pp, const DensePoints& d,
                                         const Config& q, double below, double window) {
  const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
  const Eigen::Matrix3d& r = t.linear();
  const std::array<Eigen::Matrix3d, 3> dr = rpy_rotation_derivatives(q[3], q[4], q[5]);
  const float limit = static_cast<float>(below + window);
  const double reach = std::max(0.02, 2.0 * (std::abs(below) + window));
  std::vector<Candidate> all;
  append_candidates(pp.normalized.static_part, d.static_buckets, d.moving,
                    grid_values(*pp.static_sdf, d.moving, t), t, limit, reach, true, all);
  if (pp.moving_sdf)
    append_candidates(pp.normalized.moving_part, d.moving_buckets, d.fixed,
                      grid_values(*pp.moving_sdf, d.fixed, inv), inv, limit, reach, false, all);
  std::vector<ExactContact> out;
  for (const Candidate& k : all) {
    const Mesh& other = k.moving ? pp.normalized.static_part : pp.normalized.moving_part;
    if (!(-k.u < below) || !point_inside(other, k.local, k.u, k.grid, window)) continue;
    const SdfGrid& other_grid = k.moving ? *pp.static_sdf : *pp.moving_sdf;
    const Eigen::Vector3d g =
        other_grid.gradient(k.local.cast<float>()).cast<double>().normalized();
    ExactContact c;
    c.depth = -k.u;
    c.moving_point = k.moving;
    if (k.moving) {  // local = world position of a moving point; its body coordinates:
      c.point = inv * k.local;
      c.row.head<3>() = g;
      for (int a = 0; a < 3; ++a) c.row[3 + a] = g.dot(dr[a] * c.point);
    } else {  // local = the static point in the moving frame; s - t in the world
      c.point = t * k.local;
      const Eigen::Vector3d arm = c.point - t.translation();
      c.row.head<3>() = -(r * g);
      for (int a = 0; a < 3; ++a) c.row[3 + a] = (dr[a] * g).dot(arm);
    }
    if (c.row.allFinite()) out.push_back(c);
  }
  return out;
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
