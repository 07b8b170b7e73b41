#include "app/view_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>

namespace cmg::app {
namespace {

struct ArrayHash {
  std::size_t operator()(const std::array<std::int64_t, 3>& a) const {
    std::size_t h = 1469598103934665603ull;
    for (const auto v : a) h = (h ^ static_cast<std::size_t>(v)) * 1099511628211ull;
    return h;
  }
};

// The mesh with its vertices merged per cubic cell, `cells` cells along the longest box side.
Mesh cluster(const Mesh& mesh, int cells) {
  const Eigen::AlignedBox3d box = mesh.bounds();
  const double side = std::max(box.sizes().maxCoeff(), 1e-300) / cells;
  std::unordered_map<std::array<std::int64_t, 3>, int, ArrayHash> cell_index;
  std::vector<int> vertex_cluster(mesh.vertices.size());
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    // The box's far faces belong to the last cells.
    const Eigen::Vector3d c =
        ((mesh.vertices[v] - box.min()) / side).array().floor().min(cells - 1.0).max(0.0);
    const std::array<std::int64_t, 3> key{static_cast<std::int64_t>(c.x()),
                                          static_cast<std::int64_t>(c.y()),
                                          static_cast<std::int64_t>(c.z())};
    const auto [it, added] = cell_index.emplace(key, static_cast<int>(sum.size()));
    if (added) {
      sum.emplace_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    vertex_cluster[v] = it->second;
    sum[it->second] += mesh.vertices[v];
    ++count[it->second];
  }
  Mesh out;
  out.vertices.resize(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) out.vertices[i] = sum[i] / count[i];
  std::unordered_set<std::array<std::int64_t, 3>, ArrayHash> seen;
  for (const auto& t : mesh.triangles) {
    const int a = vertex_cluster[t[0]], b = vertex_cluster[t[1]], c = vertex_cluster[t[2]];
    if (a == b || b == c || a == c) continue;
    // The same triangle in either orientation counts once (a fold of two sheets into one).
    std::array<std::int64_t, 3> key{a, b, c};
    std::sort(key.begin(), key.end());
    if (seen.insert(key).second) out.triangles.emplace_back(a, b, c);
  }
  return out;
}

}  // namespace

std::string ReducedMesh::method() const {
  if (grid_cells == 0) return "full mesh";
  return "vertex clustering on a " + std::to_string(grid_cells) +
         "-cell grid (longest side) to the triangle budget";
}

ReducedMesh reduce_to_budget(const Mesh& mesh, std::size_t budget) {
  ReducedMesh r;
  r.triangles_total = mesh.triangles.size();
  if (mesh.triangles.size() <= budget) {
    r.mesh = mesh;
    return r;
  }
  // Fewer cells give fewer triangles (not strictly, hence keep the best that fits).
  int lo = 1, hi = 2;
  while (hi < (1 << 20) && cluster(mesh, hi).triangles.size() <= budget) hi *= 2;
  lo = hi / 2;
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    (cluster(mesh, mid).triangles.size() <= budget ? lo : hi) = mid;
  }
  r.grid_cells = lo;
  r.mesh = cluster(mesh, lo);
  return r;
}

}  // namespace cmg::app
