#pragma once
// The subdivision sampler of CMG-RRT (paper Algorithms 2-3): axis-aligned boxes in the 6-D chart
// that may intersect the contact manifold, refined by bisection.
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "planner/geometry/metric.h"

namespace cmg {

struct SubdivisionLevelStats {
  int level = 0;
  int axis = 0;              ///< axis bisected at this level
  std::size_t tested = 0;    ///< children evaluated
  std::size_t kept = 0;      ///< boxes after the level
  double seconds = 0.0;
  double diagonal = 0.0;     ///< box diagonal after the level
};

class SubdivisionSampler {
 public:
  /// The root box: translation bounds x the chart's full angle ranges.
  explicit SubdivisionSampler(const ChartBounds& bounds);

  /// Bisects every box along the (common) longest axis and keeps the children whose centre
  /// satisfies |F(centre)| < D/2 (D = child diagonal). `near(q, r)` must answer |F(q)| < r and be
  /// thread-safe (two early-exit threshold queries are much cheaper than the exact F). The work
  /// runs in parallel and the result (order included) does not depend on the thread count.
  /// An empty result keeps the previous boxes (and returns false): sampling never runs dry.
  /// `stop` (may be empty), polled every 4,096 boxes, abandons the level: the previous boxes
  /// stay, nothing is recorded, and it returns false.
  bool refine(const std::function<bool(const Config&, double)>& near, int threads = 0,
              const std::function<bool()>& stop = {});

  /// How "uniformly" is measured when a box and a point in it are drawn.
  enum class Measure {
    kChart,  ///< the paper's Algorithm 3: uniform in the six chart coordinates
    kHaar,   ///< uniform translation x Haar rotation: boxes drawn in proportion to their share
             ///< of SO(3) (cos(pitch) density), so the root box samples like `trrrt`
  };
  /// A box at random, then a point in it, both uniform under `measure`.
  Config sample(std::mt19937_64& rng, Measure measure = Measure::kChart) const;

  std::size_t size() const { return centers_.size() / 6; }
  int level() const { return static_cast<int>(levels_.size()); }
  const Eigen::Matrix<double, 6, 1>& side() const { return side_; }
  double diagonal() const { return side_.norm(); }
  const std::vector<SubdivisionLevelStats>& levels() const { return levels_; }
  /// Box centre i (compact storage: 6 floats per box, one common size per level).
  Config center(std::size_t i) const;
  std::size_t memory_bytes() const { return centers_.capacity() * sizeof(float); }

 private:
  std::vector<float> centers_;
  Eigen::Matrix<double, 6, 1> side_;
  std::vector<SubdivisionLevelStats> levels_;
};

}  // namespace cmg
