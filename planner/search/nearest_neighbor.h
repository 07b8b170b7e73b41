#pragma once
// Exact nearest neighbour under d_C (wrapped angles): a static k-d tree over most points plus a
// linearly scanned tail of recent insertions, merged when the tail grows past a fraction of the
// tree (amortized O(log n) per insertion). The tree prunes with the exact per-axis lower bound of
// d_C to a node's box (circular distance to an arc on the angle axes), so results equal a brute
// force scan, ties going to the smaller index.
// A random rotation changes every chart point: rebuild() replaces them all and refits the tree
// (same leaves, new coordinates, tight boxes again: O(n), no sorting), so the planner's rotation
// every 100 extensions keeps a large tree indexed. A build costs about 34 ns per point and tree
// level (bench_micro: 0.67 s for 10^6 points, 20 levels) against 1.1-1.2 ns per point of the
// linear scan, so a tree is first built only once the queries have scanned n log2 n x 30 points
// (a build must pay for itself), and later when the tail outgrows an eighth of it. The scan runs
// over float copies of the coordinates in fixed blocks (vectorized), and only points whose float
// distance is within the float error of the best are evaluated in double: the result is still
// exactly the brute-force one (2.9-3.1x faster than the plain double scan, BM_NearestNeighborScan).
// Queries are split so that a batch can run in parallel: prepare(k) makes the (deterministic)
// build decision for the next k queries, then find() is const and thread-safe.
#include <cstdint>
#include <vector>

#include "planner/geometry/configuration.h"

namespace cmg {

class NearestNeighbors {
 public:
  void clear();
  void add(const Config& q);  ///< ids are insertion indices
  /// Takes the next id for a point that is never returned (the planner's nodes cut off by a
  /// failed lazy edge). It does not widen the float scan's error bound, as a far-away stand-in
  /// point would (one at 1e6 made every scan evaluate every point in double).
  void add_parked();
  /// Replaces every point (same ids), e.g. after the tree was re-expressed in a rotated frame.
  /// A k-d tree over the first points is refitted to their new coordinates, not dropped.
  /// `parked` (optional, one flag per point): points never returned, as add_parked().
  void rebuild(const std::vector<Config>& points, const std::vector<char>* parked = nullptr);
  /// Indexes every point in the k-d tree now (otherwise queries decide when).
  void build() { build_tree(); }
  /// Accounts for the next `queries` lookups: builds the tree now if their scanning would pay
  /// for it (deterministic, from the sequence of calls). Not thread-safe.
  void prepare(std::size_t queries);
  /// Index of the point nearest to q under d_C (ties: the smaller index); -1 when empty.
  /// Thread-safe: any number of threads may call it between modifications.
  int find(const Config& q) const;
  /// prepare(1), then find(q).
  int nearest(const Config& q) {
    prepare(1);
    return find(q);
  }
  std::size_t size() const { return points_.size(); }
  std::size_t indexed() const { return indexed_; }  ///< points in the k-d tree (rest: tail)
  /// Bytes its arrays hold (allocated capacity).
  std::size_t memory_bytes() const;

  static constexpr int kLeafSize = 16;
  static constexpr std::size_t kMinTail = 1024;      ///< tail scanned linearly before merging
  static constexpr double kBuildCostInScans = 30.0;  ///< build work per point and level, in scans
  static constexpr std::size_t kScanBlock = 64;      ///< points per vectorized scan block
  static constexpr float kScanPadding = 1e18f;       ///< coordinates of unused block slots

 private:
  struct Node {
    double lo[6], hi[6];  ///< tight bounds of the node's points
    int begin, end;       ///< range in order_ / the leaf-ordered coordinates
    int left = -1, right = -1;
  };
  struct Item {  ///< a point during the build: nth_element moves it as one contiguous record
    double c[6];
    int index;
  };
  void build_tree();
  void refit_tree();  ///< new coordinates and bounds for the indexed points, same structure
  int build_node(std::vector<Item>& items, int begin, int end);
  void push_point(const Config& q, bool parked);
  /// Scans the tail (points_[indexed_, end)) and lowers best / best_i (squared d_C).
  void scan_tail(const Config& q, double& best, int& best_i) const;

  std::vector<Config> points_;     ///< insertion order
  std::vector<float> fcoords_[6];  ///< float copies of points_, per axis (the tail scan)
  double max_abs_ = 0.0;           ///< largest coordinate magnitude (bounds the float error)
  std::size_t indexed_ = 0;        ///< points_[0, indexed_) are in the tree
  double scanned_ = 0.0;           ///< tail points scanned since the tree was last built/dropped
  std::vector<int> order_;         ///< tree order -> insertion index
  std::vector<double> coords_[6];  ///< coordinates in tree order (contiguous leaves)
  std::vector<Node> nodes_;
};

}  // namespace cmg
