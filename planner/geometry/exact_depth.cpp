#include "planner/geometry/exact_depth.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "models/stop_flag.h"
#include "models/surface_sampler.h"
#include "planner/geometry/sdf_grid.h"

namespace cmg {

TriangleBuckets::TriangleBuckets(const Mesh& mesh, double reach_) : reach(reach_) {
  Eigen::AlignedBox3d all;
  for (const auto& v : mesh.vertices) all.extend(v);
  if (all.isEmpty()) return;
  cell = std::max(2.0 * reach, all.sizes().maxCoeff() / 128.0);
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
  spheres.resize(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) boxes[t].extend(mesh.vertices[mesh.triangles[t][k]]);
    const Eigen::Vector3d c = boxes[t].center();
    double r = 0.0;
    for (int k = 0; k < 3; ++k) r = std::max(r, (mesh.vertices[mesh.triangles[t][k]] - c).norm());
    spheres[t] << c, r;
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

PointClusters::PointClusters(const std::vector<Eigen::Vector3d>& points) {
  order.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) order[i] = static_cast<std::uint32_t>(i);
  // Median splits along the longest side of each range's bounding box, down to 32 points.
  auto split = [&](auto&& self, std::uint32_t begin, std::uint32_t end) -> void {
    Eigen::AlignedBox3d box;
    for (std::uint32_t k = begin; k < end; ++k) box.extend(points[order[k]]);
    if (end - begin <= 32) {
      Cluster c;
      c.centre = box.center();
      for (std::uint32_t k = begin; k < end; ++k)
        c.radius = std::max(c.radius, (points[order[k]] - c.centre).norm());
      c.begin = begin;
      c.end = end;
      clusters.push_back(c);
      return;
    }
    int axis = 0;
    box.sizes().maxCoeff(&axis);
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) {
                       return points[a][axis] < points[b][axis] ||
                              (points[a][axis] == points[b][axis] && a < b);
                     });
    self(self, begin, mid);
    self(self, mid, end);
  };
  if (!points.empty()) split(split, 0, static_cast<std::uint32_t>(points.size()));
}

namespace {
// Every candidate of exact_depth lies within |lowest| + 2 window of the other part (0.0095 at the
// deepest valid pose), so buckets of this reach serve them all without the fallback.
constexpr double kBucketReach = 0.01;
}  // namespace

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
  auto closed = [](const Mesh& m) {
    MeshReport r;
    count_edge_defects(m, r);
    return r.open_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0;
  };
  d.static_closed = closed(pp.normalized.static_part);
  d.moving_closed = closed(pp.normalized.moving_part);
  d.moving_clusters = PointClusters(d.moving);
  d.fixed_clusters = PointClusters(d.fixed);
  d.static_buckets = TriangleBuckets(pp.normalized.static_part, kBucketReach);
  d.moving_buckets = TriangleBuckets(pp.normalized.moving_part, kBucketReach);
  return d;
}

std::vector<GridReading> low_readings(const PreparedProblem& pp, const DensePoints& d,
                                      const Config& q, float limit, float window, float& lowest) {
  const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
  struct Part {
    const SdfGrid* grid;
    const std::vector<Eigen::Vector3d>* points;
    const PointClusters* clusters;
    Eigen::Isometry3d to_grid;
  };
  std::vector<Part> parts{{pp.static_sdf.get(), &d.moving, &d.moving_clusters, t}};
  if (pp.moving_sdf) parts.push_back({pp.moving_sdf.get(), &d.fixed, &d.fixed_clusters, inv});
  // A point within r of a cluster's centre reads at least the centre's value - (L + 1) r: L bounds
  // the interpolant's gradient, and outside the grid the value adds a 1-Lipschitz distance. The
  // slack covers float rounding of both evaluations.
  struct Bound {
    float value;
    std::uint32_t part, cluster;
  };
  std::vector<Bound> bounds;
  for (std::uint32_t k = 0; k < parts.size(); ++k) {
    const Part& part = parts[k];
    const double lip = part.grid->lipschitz() + 1.0;
    for (std::uint32_t c = 0; c < part.clusters->clusters.size(); ++c) {
      const PointClusters::Cluster& cl = part.clusters->clusters[c];
      const double v = part.grid->value((part.to_grid * cl.centre).cast<float>());
      const float bound = static_cast<float>(v - lip * cl.radius - 1e-5 * (1.0 + std::abs(v)));
      // A NaN pose reads NaN everywhere, which no cut selects: last, never read (and sortable).
      bounds.push_back({std::isnan(bound) ? INFINITY : bound, k, c});
    }
  }
  const bool relative = std::isnan(limit);
  auto reading = [&](const Part& part, std::uint32_t i) {
    return part.grid->value((part.to_grid * (*part.points)[i]).cast<float>());
  };
  // Only the clusters bounded below the first cut are ever read, so only they are sorted (a full
  // sort of every cluster cost as much as the readings). With a relative cut, the cluster of the
  // lowest bound is read first, after which the cut is at most its lowest reading + window and
  // only falls.
  float cap = limit;
  if (relative && !bounds.empty()) {
    std::iter_swap(bounds.begin(), std::min_element(bounds.begin(), bounds.end(),
                                                    [](const Bound& a, const Bound& b) {
                                                      return a.value < b.value;
                                                    }));
    const Part& part = parts[bounds.front().part];
    const PointClusters::Cluster& cl = part.clusters->clusters[bounds.front().cluster];
    float first = INFINITY;
    for (std::uint32_t k = cl.begin; k < cl.end; ++k)
      first = std::min(first, reading(part, part.clusters->order[k]));
    cap = first + window;
  }
  const auto read_end =
      std::partition(bounds.begin(), bounds.end(), [cap](const Bound& b) { return b.value < cap; });
  std::sort(bounds.begin(), read_end,
            [](const Bound& a, const Bound& b) { return a.value < b.value; });
  float low = INFINITY;
  auto cut = [&] { return relative ? low + window : limit; };
  std::vector<GridReading> out;
  for (auto it = bounds.begin(); it != read_end; ++it) {
    const Bound& b = *it;
    if (!(b.value < cut())) break;  // this and every later cluster read >= the cut
    const Part& part = parts[b.part];
    const PointClusters::Cluster& cl = part.clusters->clusters[b.cluster];
    for (std::uint32_t k = cl.begin; k < cl.end; ++k) {
      const std::uint32_t i = part.clusters->order[k];
      const float g = reading(part, i);
      low = std::min(low, g);
      if (g < cut()) out.push_back({g, b.part == 0, i});
    }
  }
  // The cut only falls as `low` does, so the final one selects from what was kept. Points in the
  // order of a full scan (moving part first), so that ties resolve as they would there.
  const float final_cut = cut();
  out.erase(std::remove_if(out.begin(), out.end(),
                           [&](const GridReading& r) { return !(r.grid < final_cut); }),
            out.end());
  std::sort(out.begin(), out.end(), [](const GridReading& a, const GridReading& b) {
    return a.moving != b.moving ? a.moving : a.index < b.index;
  });
  lowest = low;
  return out;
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
      for (std::size_t k = 0; k < n; ++k) {
        // A triangle whose sphere lies beyond the nearest distance so far cannot be nearer (the
        // slack keeps float rounding of the bound from skipping a tie-breaking nearer one).
        const Eigen::Vector4d& s = buckets.spheres[list[k]];
        if ((points[i] - s.head<3>()).norm() - s[3] > u[i] + 1e-12) continue;
        u[i] = std::min(u[i], distance(points[i], list[k]));
      }
      if (!(u[i] <= buckets.reach))  // every triangle within the buckets' reach is listed
        u[i] = brute_force_distance(other, points[i]);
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

// The sign a grid reading gives a point at exact unsigned distance u from a mesh: 1 inside, 0
// outside, -1 undecided. An inside point reads -u and an outside one +u, each up to the grid's
// error; while that error is below `window` (the premise of exact_depth's candidates), a reading
// that fits only one of them settles the sign. Both fit only when u and the reading are small (a
// point at the surface); there, and wherever the reading fits neither, it is undecided.
int sign_from_reading(double u, float grid, double window) {
  const bool fits_inside = std::abs(grid + u) <= window,
             fits_outside = std::abs(grid - u) <= window;
  return fits_inside == fits_outside ? -1 : fits_inside ? 1 : 0;
}

// Whether the segment ab misses triangle (p, q, r) by a clear margin: both ends strictly on one
// side of its plane, or (Moller-Trumbore) the crossing point clearly outside it. Grazing,
// in-plane and near-edge cases count as hits.
bool segment_misses(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p,
                    const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  constexpr double kTol = 1e-6;
  const Eigen::Vector3d e1 = q - p, e2 = r - p, normal = e1.cross(e2);
  const double da = normal.dot(a - p), db = normal.dot(b - p);
  const double side_tol = kTol * normal.norm() * (a - b).norm();
  if ((da > side_tol && db > side_tol) || (da < -side_tol && db < -side_tol)) return true;
  const Eigen::Vector3d dir = b - a;
  const Eigen::Vector3d h = dir.cross(e2);
  const double det = e1.dot(h);
  if (!(std::abs(det) > kTol * dir.norm() * e1.norm() * e2.norm())) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = a - p;
  const double u = inv * s.dot(h);
  if (u < -kTol || u > 1.0 + kTol) return true;
  const Eigen::Vector3d qv = s.cross(e1);
  const double v = inv * dir.dot(qv);
  if (v < -kTol || u + v > 1.0 + kTol) return true;
  const double t = inv * e2.dot(qv);
  return t < -kTol || t > 1.0 + kTol;
}

// Whether the segment from `from` to p meets no triangle of `mesh`. Requires |p - from| <=
// buckets.reach: every triangle that comes that close to p is listed in p's cell.
bool segment_clear(const Mesh& mesh, const TriangleBuckets& buckets, const Eigen::Vector3d& from,
                   const Eigen::Vector3d& p) {
  std::size_t n = 0;
  const std::uint32_t* list = buckets.near(p, n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3i& t = mesh.triangles[list[k]];
    if (!segment_misses(from, p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]))
      return false;
  }
  return true;
}

// The sign of a point the reading leaves undecided (at the surface), for a closed mesh (no open,
// non-manifold or misoriented edges: its winding number is constant off the surface): step from p
// along the grid's gradient, both ways, to a point the grid reads beyond the window (so its sign
// is the reading's, by the same premise); if the segment meets no triangle, p has that sign.
// Otherwise, or for other meshes, the winding number.
bool undecided_inside(const Mesh& mesh, const TriangleBuckets& buckets, const SdfGrid& grid,
                      bool closed, const Eigen::Vector3d& p, double window) {
  if (closed && 2.0 * window <= buckets.reach) {
    const Eigen::Vector3d n = grid.gradient(p.cast<float>()).cast<double>().normalized();
    if (n.allFinite())
      for (double side : {1.0, -1.0}) {
        const Eigen::Vector3d r = p + side * 2.0 * window * n;
        const double g = grid.value(r.cast<float>());
        if (std::abs(g) > window && segment_clear(mesh, buckets, r, p)) return g < 0.0;
      }
  }
  return winding_number(mesh, p) > 0.5;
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

// Appends the readings of one part's points (`moving`) as candidates, carried into the other
// mesh's frame by `to_other`.
void append_candidates(const Mesh& other, const TriangleBuckets& buckets,
                       const std::vector<Eigen::Vector3d>& pts,
                       const std::vector<GridReading>& readings, bool moving,
                       const Eigen::Isometry3d& to_other, double reach,
                       std::vector<Candidate>& out) {
  std::vector<Eigen::Vector3d> local;
  std::vector<const GridReading*> kept;
  for (const GridReading& r : readings)
    if (r.moving == moving) {
      local.push_back(to_other * pts[r.index]);
      kept.push_back(&r);
    }
  if (local.empty()) return;
  const std::vector<double> u = local_distances(other, buckets, local, reach);
  for (std::size_t k = 0; k < local.size(); ++k)
    out.push_back({u[k], kept[k]->grid, moving, kept[k]->index, local[k]});
}

// Whether a candidate lies inside the other part: the reading's sign, else undecided_inside.
bool candidate_inside(const PreparedProblem& pp, const DensePoints& d, const Candidate& c,
                      double window) {
  const int sign = sign_from_reading(c.u, c.grid, window);
  if (sign >= 0) return sign == 1;
  return c.moving ? undecided_inside(pp.normalized.static_part, d.static_buckets, *pp.static_sdf,
                                     d.static_closed, c.local, window)
                  : undecided_inside(pp.normalized.moving_part, d.moving_buckets, *pp.moving_sdf,
                                     d.moving_closed, c.local, window);
}

}  // namespace

ExactDepth exact_depth(const PreparedProblem& pp, const DensePoints& d, const Config& q,
                       double window) {
  const Eigen::Isometry3d t = config_to_isometry(q), inv = t.inverse();
  float lowest = INFINITY;
  const std::vector<GridReading> low =
      low_readings(pp, d, q, NAN, static_cast<float>(window), lowest);
  ExactDepth best;
  best.depth = INFINITY;
  best.grid_dense = lowest;
  // Candidates of both parts (the window's points), then signs from the farthest candidate down:
  // the first inside one is the deepest point.
  const double reach = std::max(kBucketReach, std::abs(lowest) + 2.0 * window);
  std::vector<Candidate> all;
  append_candidates(pp.normalized.static_part, d.static_buckets, d.moving, low, true, t, reach,
                    all);
  if (pp.moving_sdf)
    append_candidates(pp.normalized.moving_part, d.moving_buckets, d.fixed, low, false, inv, reach,
                      all);
  if (all.empty()) return best;
  auto inside = [&](const Candidate& c) { return candidate_inside(pp, d, c, window); };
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
  float lowest = INFINITY;
  const std::vector<GridReading> low = low_readings(pp, d, q, static_cast<float>(below + window),
                                                    static_cast<float>(window), lowest);
  const double reach = std::max(kBucketReach, std::abs(lowest) + 2.0 * window);
  std::vector<Candidate> all;
  append_candidates(pp.normalized.static_part, d.static_buckets, d.moving, low, true, t, reach,
                    all);
  if (pp.moving_sdf)
    append_candidates(pp.normalized.moving_part, d.moving_buckets, d.fixed, low, false, inv, reach,
                      all);
  std::vector<ExactContact> out;
  for (const Candidate& k : all) {
    if (!(-k.u < below) || !candidate_inside(pp, d, k, window)) continue;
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
                                const ExactPathConfig& config, int threads,
                                const std::atomic<bool>* stop) {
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
      if (!stop_requested(stop))
        depth[k] = exact_depth(pp, dense, pose_to_config(poses[todo[k]])).depth;
    if (stop_requested(stop)) {
      r.interrupted = true;
      return r;
    }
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
