#pragma once
// Bounding-box tree (median split on the longest axis of the box centres, 4 items per leaf)
// shared by the mesh queries and the FCL piece broadphase.
#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

namespace cmg::sim {

class BoxTree {
 public:
  struct Node {
    Eigen::AlignedBox3d box;
    int begin = 0, end = 0;  ///< leaf: item range in order()
    int left = -1, right = -1;
    bool leaf() const { return left < 0; }
  };

  BoxTree() = default;
  explicit BoxTree(std::vector<Eigen::AlignedBox3d> boxes) : boxes_(std::move(boxes)) {
    order_.resize(boxes_.size());
    for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = static_cast<int>(i);
    if (!order_.empty()) build(0, static_cast<int>(order_.size()));
  }

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<int>& order() const { return order_; }
  const Eigen::AlignedBox3d& item_box(int i) const { return boxes_[i]; }

  /// Calls f(item) for every item whose box overlaps `box`.
  template <class F>
  void query(const Eigen::AlignedBox3d& box, F&& f) const {
    if (nodes_.empty()) return;
    int stack[128], top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (!n.box.intersects(box)) continue;
      if (n.leaf()) {
        for (int i = n.begin; i < n.end; ++i)
          if (boxes_[order_[i]].intersects(box)) f(order_[i]);
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
  }

 private:
  int build(int begin, int end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Eigen::AlignedBox3d box, centres;
    for (int i = begin; i < end; ++i) {
      box.extend(boxes_[order_[i]]);
      centres.extend(boxes_[order_[i]].center());
    }
    nodes_[id].box = box;
    if (end - begin <= 4) {
      nodes_[id].begin = begin;
      nodes_[id].end = end;
      return id;
    }
    int axis;
    centres.sizes().maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(
        order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
        [&](int a, int b) { return boxes_[a].center()[axis] < boxes_[b].center()[axis]; });
    const int left = build(begin, mid);
    const int right = build(mid, end);
    nodes_[id].left = left;
    nodes_[id].right = right;
    return id;
  }

  std::vector<Eigen::AlignedBox3d> boxes_;
  std::vector<Node> nodes_;
  std::vector<int> order_;
};

}  // namespace cmg::sim
