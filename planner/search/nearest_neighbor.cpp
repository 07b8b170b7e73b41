#include "planner/search/nearest_neighbor.h"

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

// Float squared d_C from qf to the kScanBlock points of a block (fixed trip count, one fused
// pass: the compiler vectorizes it).
inline void block_distances(const std::vector<float> (&coords)[6], std::size_t b0, const float* qf,
                            float two_pi, float* __restrict d) {
  const float* __restrict x = coords[0].data() + b0;
  const float* __restrict y = coords[1].data() + b0;
  const float* __restrict z = coords[2].data() + b0;
  const float* __restrict r = coords[3].data() + b0;
  const float* __restrict p = coords[4].data() + b0;
  const float* __restrict w = coords[5].data() + b0;
  auto angle = [two_pi](float a, float b) {
    const float t = std::fabs(a - b), u = two_pi - t;
    const float m = u < t ? u : t;
    return m * m;
  };
  for (std::size_t i = 0; i < NearestNeighbors::kScanBlock; ++i) {
    const float dx = x[i] - qf[0], dy = y[i] - qf[1], dz = z[i] - qf[2];
    d[i] =
        dx * dx + dy * dy + dz * dz + angle(r[i], qf[3]) + angle(p[i], qf[4]) + angle(w[i], qf[5]);
  }
}

// Keeps the nearer of (best, best_i) and (d, i); equal distances go to the smaller index, as a
// scan in index order does.
inline void keep_nearer(double d, int i, double& best, int& best_i) {
  if (d < best || (d == best && i < best_i)) {
    best = d;
    best_i = i;
  }
}

}  // namespace

void NearestNeighbors::clear() {
  points_.clear();
  for (auto& c : fcoords_) c.clear();
  max_abs_ = 0.0;
  indexed_ = 0;
  scanned_ = 0.0;
  order_.clear();
  for (auto& c : coords_) c.clear();
  nodes_.clear();
}

void NearestNeighbors::push_point(const Config& q, bool parked) {
  // A parked point sits at the padding's distance on the translation axes (angles 0: a box's
  // arc bound needs angles on the circle), in float and double: it never qualifies, and it stays
  // out of max_abs_, which scales the float scan's error bound.
  Config p = q;
  if (parked) p << kScanPadding, kScanPadding, kScanPadding, 0.0, 0.0, 0.0;
  points_.push_back(p);
  // fcoords_ holds whole scan blocks; the unused end is padding far from every query.
  const std::size_t slot = points_.size() - 1;
  if (slot >= fcoords_[0].size())
    for (auto& c : fcoords_) c.resize(c.size() + kScanBlock, kScanPadding);
  for (int a = 0; a < 6; ++a) fcoords_[a][slot] = static_cast<float>(p[a]);
  if (parked) return;
  for (int a = 0; a < 6; ++a) max_abs_ = std::max(max_abs_, std::abs(q[a]));
}

void NearestNeighbors::add(const Config& q) {
  push_point(q, false);
  const std::size_t tail = points_.size() - indexed_;
  if (indexed_ > 0 && tail > std::max(kMinTail, indexed_ / 8)) build_tree();
}

void NearestNeighbors::add_parked() {
  push_point(Config::Zero(), true);
  const std::size_t tail = points_.size() - indexed_;
  if (indexed_ > 0 && tail > std::max(kMinTail, indexed_ / 8)) build_tree();
}

void NearestNeighbors::rebuild(const std::vector<Config>& points, const std::vector<char>* parked) {
  points_.clear();
  for (auto& c : fcoords_) {
    c.clear();
    c.reserve(points.size() + kScanBlock);
  }
  max_abs_ = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) push_point(points[i], parked && (*parked)[i]);
  if (indexed_ > 0 && indexed_ <= points_.size()) {
    refit_tree();
    return;
  }
  // No tree yet: one is built once the queries' scanning (counted across rebuilds) pays for it.
  indexed_ = 0;
  nodes_.clear();
}

void NearestNeighbors::refit_tree() {
  // The same points in the same leaves, with their new coordinates and tight bounds again: a
  // search needs only the boxes to be bounds, never the split planes. Points that were near each
  // other are still near (a rotation moves chart points continuously, except across an angle's
  // seam or near the gimbal poles, where a box only grows), so the leaves stay compact.
  for (std::size_t i = 0; i < indexed_; ++i) {
    const Config& q = points_[order_[i]];
    for (int a = 0; a < 6; ++a) coords_[a][i] = q[a];
  }
  // Children have larger ids than their parent (preorder), so a reverse pass sees them first.
  for (std::size_t k = nodes_.size(); k-- > 0;) {
    Node& n = nodes_[k];
    for (int a = 0; a < 6; ++a) {
      n.lo[a] = std::numeric_limits<double>::infinity();
      n.hi[a] = -std::numeric_limits<double>::infinity();
    }
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i)
        for (int a = 0; a < 6; ++a) {
          n.lo[a] = std::min(n.lo[a], coords_[a][i]);
          n.hi[a] = std::max(n.hi[a], coords_[a][i]);
        }
    } else {
      const Node &l = nodes_[n.left], &r = nodes_[n.right];
      for (int a = 0; a < 6; ++a) {
        n.lo[a] = std::min(l.lo[a], r.lo[a]);
        n.hi[a] = std::max(l.hi[a], r.hi[a]);
      }
    }
  }
}

std::size_t NearestNeighbors::memory_bytes() const {
  std::size_t b = points_.capacity() * sizeof(Config) + order_.capacity() * sizeof(int) +
                  nodes_.capacity() * sizeof(Node);
  for (int a = 0; a < 6; ++a)
    b += fcoords_[a].capacity() * sizeof(float) + coords_[a].capacity() * sizeof(double);
  return b;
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

void NearestNeighbors::prepare(std::size_t queries) {
  if (points_.empty()) return;
  const std::size_t tail = points_.size() - indexed_;
  if (tail > kMinTail) {
    scanned_ += static_cast<double>(tail) * static_cast<double>(queries);
    const double n = static_cast<double>(points_.size());
    if (scanned_ > kBuildCostInScans * n * std::log2(n)) build_tree();
  }
}

void NearestNeighbors::scan_tail(const Config& q, double& best, int& best_i) const {
  // Bound e on |float distance - d_C|, with M the largest coordinate magnitude: rounding the two
  // coordinates and their difference moves an axis term by <= 4 M 2^-24 (the wrap 2 pi - d adds
  // as much again on angles), <= 1.2e-6 M over six axes; the float sum of squares adds a
  // relative 4e-7 of d <= 6 M. e = 4e-6 M covers both with room. Any point at least as near as
  // the exact best d* has a float distance below d* + e <= (float minimum + e) + e, so a point
  // above min(sqrt(best) + e, float minimum + 2e) is skipped without evaluating it in double.
  double magnitude = std::max(max_abs_, 4.0);
  for (int a = 0; a < 6; ++a) magnitude = std::max(magnitude, std::abs(q[a]));
  const double float_error = 4e-6 * magnitude;
  const float two_pi = static_cast<float>(kTwoPi);
  float qf[6];
  for (int a = 0; a < 6; ++a) qf[a] = static_cast<float>(q[a]);
  float running = std::numeric_limits<float>::infinity();  // float minimum so far (squared)
  // Whole blocks from the one holding indexed_ (tree points scanned again are harmless) to the
  // padding, whose huge coordinates never qualify.
  const std::size_t n = points_.size(), padded = fcoords_[0].size();
  for (std::size_t b0 = indexed_ / kScanBlock * kScanBlock; b0 < padded; b0 += kScanBlock) {
    float d[kScanBlock];
    block_distances(fcoords_, b0, qf, two_pi, d);
    // Eight running minima (vectorizes; a single one is a serial chain), then their minimum.
    float lanes[8];
    std::fill(lanes, lanes + 8, std::numeric_limits<float>::infinity());
    for (std::size_t j = 0; j < kScanBlock; j += 8)
      for (int l = 0; l < 8; ++l) lanes[l] = d[j + l] < lanes[l] ? d[j + l] : lanes[l];
    const float block_min = *std::min_element(lanes, lanes + 8);
    running = std::min(running, block_min);
    const double limit = std::min(std::sqrt(best) + float_error,
                                  std::sqrt(static_cast<double>(running)) + 2.0 * float_error);
    const double limit_sq = limit * limit;
    if (static_cast<double>(block_min) > limit_sq) continue;
    for (std::size_t i = 0; i < kScanBlock && b0 + i < n; ++i) {
      if (static_cast<double>(d[i]) > limit_sq) continue;
      const std::size_t p = b0 + i;
      double e = 0.0;
      for (int a = 0; a < 6; ++a) e += axis_term(a, points_[p][a], q[a]);
      keep_nearer(e, static_cast<int>(p), best, best_i);
    }
  }
}

int NearestNeighbors::find(const Config& q) const {
  if (points_.empty()) return -1;
  double best = std::numeric_limits<double>::infinity();
  int best_i = std::numeric_limits<int>::max();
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
          keep_nearer(d, order_[i], best, best_i);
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
  scan_tail(q, best, best_i);
  return best_i;
}

}  // namespace cmg
