#include "models/winding_number.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace cmg {
namespace {

constexpr int kLeafSize = 8;
constexpr double kInvFourPi = 0.07957747154594767;  // 1 / (4 pi)

}  // namespace

double triangle_winding(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(num, den) * kInvFourPi;
}

WindingNumberTree::WindingNumberTree(const Mesh& mesh) : mesh_(mesh) {
  const int n = static_cast<int>(mesh.triangles.size());
  order_.resize(n);
  centroids_.resize(n);
  for (int t = 0; t < n; ++t) {
    order_[t] = t;
    const Eigen::Vector3i& tri = mesh.triangles[t];
    centroids_[t] = (mesh.vertices[tri[0]] + mesh.vertices[tri[1]] + mesh.vertices[tri[2]]) / 3.0;
  }
  margin_ = 1e-9 * std::max(1.0, mesh.bounds().diagonal().norm());
  nodes_.reserve(2 * (n / kLeafSize + 1));
  if (n > 0) build(0, n);
  boundary(0, n, boundary_a_, boundary_b_);
  for (std::size_t i = 0; i < boundary_a_.size(); ++i)
    boundary_length_ += (boundary_b_[i] - boundary_a_[i]).norm();
}

int WindingNumberTree::build(int first, int count) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.first = first;
  node.count = count;
  for (int i = first; i < first + count; ++i)
    for (int c = 0; c < 3; ++c) node.box.extend(mesh_.vertices[mesh_.triangles[order_[i]][c]]);
  node.apex = node.box.center();
  make_cap(node);
  if (count > kLeafSize) {
    // Median split of the centroids along the box's longest axis.
    int axis;
    node.box.sizes().maxCoeff(&axis);
    const int half = count / 2;
    std::nth_element(order_.begin() + first, order_.begin() + first + half,
                     order_.begin() + first + count,
                     [&](int a, int b) { return centroids_[a][axis] < centroids_[b][axis]; });
    node.left = build(first, half);
    node.right = build(first + half, count - half);
  }
  nodes_[index] = node;
  return index;
}

void WindingNumberTree::boundary(int first, int count, std::vector<Eigen::Vector3d>& a,
                                 std::vector<Eigen::Vector3d>& b) const {
  // Net use of each undirected edge (+1 for lo->hi, -1 for hi->lo): what remains is the patch's
  // boundary, a closed chain. Sorted, so the summation order does not depend on hashing.
  std::unordered_map<std::uint64_t, int> net;
  net.reserve(3 * count);
  for (int i = first; i < first + count; ++i) {
    const Eigen::Vector3i& t = mesh_.triangles[order_[i]];
    for (int c = 0; c < 3; ++c) {
      const int u = t[c], v = t[(c + 1) % 3];
      const auto lo = static_cast<std::uint64_t>(std::min(u, v));
      const auto hi = static_cast<std::uint64_t>(std::max(u, v));
      net[(lo << 32) | hi] += u < v ? 1 : -1;
    }
  }
  std::vector<std::pair<std::uint64_t, int>> sorted;
  for (const auto& [key, uses] : net)
    if (uses != 0) sorted.emplace_back(key, uses);
  std::sort(sorted.begin(), sorted.end());
  for (const auto& [key, uses] : sorted) {
    const int lo = static_cast<int>(key >> 32), hi = static_cast<int>(key & 0xffffffffu);
    for (int k = 0; k < std::abs(uses); ++k) {
      a.push_back(mesh_.vertices[uses > 0 ? lo : hi]);
      b.push_back(mesh_.vertices[uses > 0 ? hi : lo]);
    }
  }
}

void WindingNumberTree::make_cap(Node& node) {
  std::vector<Eigen::Vector3d> a, b;
  boundary(node.first, node.count, a, b);
  if (a.size() >= static_cast<std::size_t>(node.count)) return;  // the triangles are cheaper
  node.cap_first = static_cast<int>(cap_a_.size());
  node.cap_count = static_cast<int>(a.size());
  cap_a_.insert(cap_a_.end(), a.begin(), a.end());
  cap_b_.insert(cap_b_.end(), b.begin(), b.end());
}

double WindingNumberTree::boundary_distance(const Eigen::Vector3d& p) const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < boundary_a_.size(); ++i) {
    const Eigen::Vector3d ab = boundary_b_[i] - boundary_a_[i];
    const double len2 = ab.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - boundary_a_[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (boundary_a_[i] + t * ab - p).norm());
  }
  return best;
}

double WindingNumberTree::query(int index, const Eigen::Vector3d& p) const {
  const Node& node = nodes_[index];
  // Outside the box, the patch and the cap (its boundary fanned to the box centre) bound no
  // volume around p, so both have the same winding number at p.
  if (node.cap_count >= 0 && node.box.exteriorDistance(p) > margin_) {
    double w = 0.0;
    const Eigen::Vector3d c = node.apex - p;
    for (int i = node.cap_first; i < node.cap_first + node.cap_count; ++i)
      w += triangle_winding(c, cap_a_[i] - p, cap_b_[i] - p);
    return w;
  }
  if (node.left < 0) {
    double w = 0.0;
    for (int i = node.first; i < node.first + node.count; ++i) {
      const Eigen::Vector3i& t = mesh_.triangles[order_[i]];
      w += triangle_winding(mesh_.vertices[t[0]] - p, mesh_.vertices[t[1]] - p,
                            mesh_.vertices[t[2]] - p);
    }
    return w;
  }
  return query(node.left, p) + query(node.right, p);
}

double WindingNumberTree::operator()(const Eigen::Vector3d& p) const {
  return nodes_.empty() ? 0.0 : query(0, p);
}

}  // namespace cmg
