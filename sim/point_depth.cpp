#include "sim/point_depth.h"

#include <omp.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <queue>

#include "models/surface_sampler.h"

namespace cmg::sim {
namespace {

std::vector<Eigen::Vector3d> surface_points(const Mesh& mesh, int area_samples,
                                            std::uint64_t seed) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : sample_surface(mesh, area_samples, seed).points)
    out.push_back(p.cast<double>());
  out.insert(out.end(), mesh.vertices.begin(), mesh.vertices.end());
  return out;
}

struct Deepest {
  double value = std::numeric_limits<double>::infinity();
  std::size_t index = 0;  ///< moving points first, then static ones
  // Lower value, ties to the lower index: the result does not depend on the thread count.
  bool beats(const Deepest& o) const {
    return value < o.value || (value == o.value && index < o.index);
  }
};

}  // namespace

PointDepth::PointDepth(const Mesh& static_mesh, const Mesh& moving_mesh,
                       const PointDepthConfig& config)
    : static_query_(static_mesh),
      moving_query_(moving_mesh),
      static_box_(static_mesh.bounds()),
      moving_box_(moving_mesh.bounds()),
      moving_points_(surface_points(moving_mesh, config.area_samples, config.seed)),
      static_points_(surface_points(static_mesh, config.area_samples, config.seed + 1)),
      moving_tree_(build_tree(moving_points_, 0)),
      static_tree_(build_tree(static_points_, moving_points_.size())) {}

PointDepth::PointTree PointDepth::build_tree(const std::vector<Eigen::Vector3d>& points,
                                             std::size_t offset) {
  constexpr int kLeaf = 32;
  PointTree t;
  std::vector<int> order(points.size());
  std::iota(order.begin(), order.end(), 0);
  // Recursive median splits along the longest side of each range's bounding box.
  auto build = [&](auto&& self, int begin, int end) -> int {
    Eigen::AlignedBox3d box;
    for (int i = begin; i < end; ++i) box.extend(points[order[i]]);
    const int id = static_cast<int>(t.nodes.size());
    t.nodes.emplace_back();
    t.nodes[id].centre = box.center();
    t.nodes[id].begin = begin;
    t.nodes[id].end = end;
    double r2 = 0.0;
    for (int i = begin; i < end; ++i)
      r2 = std::max(r2, (points[order[i]] - t.nodes[id].centre).squaredNorm());
    t.nodes[id].radius = std::sqrt(r2);
    if (end - begin <= kLeaf) return id;
    int axis = 0;
    box.sizes().maxCoeff(&axis);
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int a, int b) { return points[a][axis] < points[b][axis]; });
    const int left = self(self, begin, mid);
    const int right = self(self, mid, end);
    t.nodes[id].left = left;
    t.nodes[id].right = right;
    return id;
  };
  if (!points.empty()) build(build, 0, static_cast<int>(points.size()));
  for (const int i : order) {
    t.points.push_back(points[i]);
    t.index.push_back(offset + static_cast<std::size_t>(i));
  }
  return t;
}

PointDepthResult PointDepth::at(const Eigen::Isometry3d& pose) const {
  const Eigen::Isometry3d inverse = pose.inverse();
  // Part 0: moving points in the static part; part 1: static points in the moving part.
  const PointTree* trees[2] = {&moving_tree_, &static_tree_};
  const MeshQuery* queries[2] = {&static_query_, &moving_query_};
  const Eigen::AlignedBox3d* boxes[2] = {&static_box_, &moving_box_};
  auto placed = [&](int part, const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return part == 0 ? Eigen::Vector3d(pose * p) : Eigen::Vector3d(inverse * p);
  };
  struct Item {
    double bound;
    int part, node;
    bool operator>(const Item& o) const {  // a fixed order: the same visits on every run
      return bound > o.bound ||
             (bound == o.bound && (part > o.part || (part == o.part && node > o.node)));
    }
  };
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  constexpr double kNone = std::numeric_limits<double>::infinity();  // no point in the box
  // Lowest possible signed distance of the node's points, +inf when its sphere misses the box
  // that every counted point lies in.
  auto bound = [&](int part, int node) {
    const auto& n = trees[part]->nodes[node];
    const Eigen::Vector3d c = placed(part, n.centre);
    if (boxes[part]->exteriorDistance(c) > n.radius) return kNone;
    return queries[part]->signed_distance(c) - n.radius;
  };
  for (int part = 0; part < 2; ++part)
    if (!trees[part]->nodes.empty())
      if (const double b = bound(part, 0); b < kNone) open.push({b, part, 0});
  // Rounding slack on the bound: a node is skipped only when clearly above the best.
  constexpr double kSlack = 1e-12;
  Deepest best;
  while (!open.empty()) {
    const Item it = open.top();
    open.pop();
    if (!(it.bound <= best.value + kSlack)) break;  // every open node is above it
    const auto& tree = *trees[it.part];
    const auto& n = tree.nodes[it.node];
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const Eigen::Vector3d p = placed(it.part, tree.points[i]);
        if (!boxes[it.part]->contains(p)) continue;
        if (const Deepest here{queries[it.part]->signed_distance(p), tree.index[i]};
            here.beats(best))
          best = here;
      }
      continue;
    }
    for (const int child : {n.left, n.right}) {
      const double b = bound(it.part, child);
      if (b < kNone && b <= best.value + kSlack) open.push({b, it.part, child});
    }
  }
  return result(best.value, best.index, pose);
}

PointDepthResult PointDepth::brute_force(const Eigen::Isometry3d& pose, int threads) const {
  const Eigen::Isometry3d inverse = pose.inverse();
  const std::size_t nm = moving_points_.size();
  const long n = static_cast<long>(nm + static_points_.size());
  // Point k at the pose, in the frame of the part it may be inside.
  auto placed = [&](std::size_t k) -> Eigen::Vector3d {
    return k < nm ? Eigen::Vector3d(pose * moving_points_[k])
                  : Eigen::Vector3d(inverse * static_points_[k - nm]);
  };
  Deepest best;
#pragma omp parallel if (!omp_in_parallel()) \
    num_threads(threads > 0 ? threads : omp_get_max_threads())
  {
    Deepest mine;
#pragma omp for schedule(static, 4096) nowait
    for (long i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Eigen::Vector3d p = placed(k);
      const bool moving = k < nm;
      if (!(moving ? static_box_ : moving_box_).contains(p)) continue;
      const double d = (moving ? static_query_ : moving_query_).signed_distance(p);
      if (const Deepest here{d, k}; here.beats(mine)) mine = here;
    }
#pragma omp critical
    if (mine.beats(best)) best = mine;
  }
  return result(best.value, best.index, pose);
}

PointDepthResult PointDepth::result(double clearance, std::size_t index,
                                    const Eigen::Isometry3d& pose) const {
  PointDepthResult r;
  r.clearance = clearance;
  if (clearance < std::numeric_limits<double>::infinity()) {
    const std::size_t nm = moving_points_.size();
    r.moving_point = index < nm;
    r.world =
        r.moving_point ? Eigen::Vector3d(pose * moving_points_[index]) : static_points_[index - nm];
  }
  return r;
}

}  // namespace cmg::sim
