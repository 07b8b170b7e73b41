#include "planner/nearest_neighbor.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cmg {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// Squared contribution of one axis: plain on translations (0-2), shortest way round on angles.
inline double axis_term(int axis, double a, double b) {
  double d = std::abs(a - b);
  if (axis >= 3) d = std::min(d, kTwoPi - d);
  return d * d;
}

// Squared lower bound of one axis's term over the interval [lo, hi]: zero inside; outside, the
// nearer end (on the circle, any path into the arc enters through one of its ends).
inline double axis_bound(int axis, double q, double lo, double hi) {
  if (q >= lo && q <= hi) return 0.0;
  return std::min(axis_term(axis, q, lo), axis_term(axis, q, hi));
}

}  // namespace

void NearestNeighbors::clear() {
  points_.clear();
  indexed_ = 0;
  scanned_ = 0.0;
  order_.clear();
  for (auto& c : coords_) c.clear();
  nodes_.clear();
}

void NearestNeighbors::add(const Config& q) {
  points_.push_back(q);
  const std::size_t tail = points_.size() - indexed_;
  if (indexed_ > 0 && tail > std::max(kMinTail, indexed_ / 8)) build_tree();
}

void NearestNeighbors::rebuild(const std::vector<Config>& points) {
  points_ = points;
  indexed_ = 0;  // the tree is built again once queries make it worth it
  scanned_ = 0.0;
  nodes_.clear();
}

void NearestNeighbors::build_tree() {
  indexed_ = points_.size();
  scanned_ = 0.0;
  std::vector<Item> items(indexed_);
  for (std::size_t i = 0; i < indexed_; ++i) {
    for (int a = 0; a < 6; ++a) items[i].c[a] = points_[i][a];
    items[i].index = static_cast<int>(i);
  }
  nodes_.clear();
  nodes_.reserve(2 * (indexed_ / kLeafSize + 1));
  if (indexed_ > 0) build_node(items, 0, static_cast<int>(indexed_));
  order_.resize(indexed_);
  for (int a = 0; a < 6; ++a) coords_[a].resize(indexed_);
  for (std::size_t i = 0; i < indexed_; ++i) {
    order_[i] = items[i].index;
    for (int a = 0; a < 6; ++a) coords_[a][i] = items[i].c[a];
  }
}

int NearestNeighbors::build_node(std::vector<Item>& items, int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.push_back(Node{});
  nodes_[id].begin = begin;
  nodes_[id].end = end;
  double lo[6], hi[6];  // the node's tight bounds (nodes_ may reallocate while children build)
  for (int a = 0; a < 6; ++a) {
    lo[a] = std::numeric_limits<double>::infinity();
    hi[a] = -std::numeric_limits<double>::infinity();
  }
  if (end - begin <= kLeafSize) {
    for (int i = begin; i < end; ++i)
      for (int a = 0; a < 6; ++a) {
        lo[a] = std::min(lo[a], items[i].c[a]);
        hi[a] = std::max(hi[a], items[i].c[a]);
      }
  } else {
    // Split the widest axis at the median; the spread is estimated on a strided subset (cheap,
    // and any axis keeps the search exact).
    double slo[6], shi[6];
    for (int a = 0; a < 6; ++a) {
      slo[a] = std::numeric_limits<double>::infinity();
      shi[a] = -std::numeric_limits<double>::infinity();
    }
    const int stride = std::max(1, (end - begin) / 256);
    for (int i = begin; i < end; i += stride)
      for (int a = 0; a < 6; ++a) {
        slo[a] = std::min(slo[a], items[i].c[a]);
        shi[a] = std::max(shi[a], items[i].c[a]);
      }
    int axis = 0;
    for (int a = 1; a < 6; ++a)
      if (shi[a] - slo[a] > shi[axis] - slo[axis]) axis = a;
    const int mid = begin + (end - begin) / 2;
    std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                     [axis](const Item& x, const Item& y) { return x.c[axis] < y.c[axis]; });
    const int left = build_node(items, begin, mid);
    const int right = build_node(items, mid, end);
    nodes_[id].left = left;
    nodes_[id].right = right;
    for (int a = 0; a < 6; ++a) {  // tight bounds: the union of the children's
      lo[a] = std::min(nodes_[left].lo[a], nodes_[right].lo[a]);
      hi[a] = std::max(nodes_[left].hi[a], nodes_[right].hi[a]);
    }
  }
  std::copy(lo, lo + 6, nodes_[id].lo);
  std::copy(hi, hi + 6, nodes_[id].hi);
  return id;
}

int NearestNeighbors::nearest(const Config& q) {
  if (points_.empty()) return -1;
  const std::size_t tail = points_.size() - indexed_;
  if (tail > kMinTail) {
    scanned_ += static_cast<double>(tail);
    const double n = static_cast<double>(points_.size());
    if (scanned_ > kBuildCostInScans * n * std::log2(n)) build_tree();
  }
  double best = std::numeric_limits<double>::infinity();
  int best_i = std::numeric_limits<int>::max();
  auto consider = [&](double d, int i) {
    if (d < best || (d == best && i < best_i)) {
      best = d;
      best_i = i;
    }
  };
  auto bound = [&](const Node& n) {
    double b = 0.0;
    for (int a = 0; a < 6; ++a) b += axis_bound(a, q[a], n.lo[a], n.hi[a]);
    return b;
  };
  if (!nodes_.empty()) {
    // Depth first, nearer child first; a node is skipped when its bound cannot beat the best
    // (equal bounds are visited: they may hold a tie with a smaller index).
    struct Entry {
      int node;
      double bound;
    };
    Entry stack[128];
    int top = 0;
    stack[top++] = {0, bound(nodes_[0])};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.bound > best) continue;
      const Node& n = nodes_[e.node];
      if (n.left < 0) {
        for (int i = n.begin; i < n.end; ++i) {
          double d = 0.0;
          for (int a = 0; a < 6; ++a) d += axis_term(a, coords_[a][i], q[a]);
          consider(d, order_[i]);
        }
        continue;
      }
      const double bl = bound(nodes_[n.left]), br = bound(nodes_[n.right]);
      if (bl <= br) {
        stack[top++] = {n.right, br};
        stack[top++] = {n.left, bl};
      } else {
        stack[top++] = {n.left, bl};
        stack[top++] = {n.right, br};
      }
    }
  }
  for (std::size_t i = indexed_; i < points_.size(); ++i) {
    double d = 0.0;
    for (int a = 0; a < 6; ++a) d += axis_term(a, points_[i][a], q[a]);
    consider(d, static_cast<int>(i));
  }
  return best_i;
}

}  // namespace cmg
