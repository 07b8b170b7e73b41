#include "planner/search/manifold_projection.h"

#include <algorithm>
#include <cmath>

namespace cmg {

Config project_to_manifold(const ClearanceOracle& oracle, const Config& q_in, int max_steps,
                           double tolerance, double max_step, const ChartBounds& bounds,
                           std::vector<Contact>& scratch, ManifoldProjectionStats* stats) {
  Config q = q_in;
  int steps = 0;
  double f = oracle.clearance(q);
  while (steps < max_steps && std::abs(f) >= tolerance) {
    // The band scan and the minimum round differently: search a little around F for the sample
    // that attains it.
    const double pad = 1e-4 + 1e-4 * std::abs(f);
    oracle.samples_in_band(q, scratch, f - pad, f + pad);
    if (scratch.empty()) break;
    const auto lowest = std::min_element(
        scratch.begin(), scratch.end(),
        [](const Contact& a, const Contact& b) { return a.distance < b.distance; });
    const ConstraintRow g = lowest->row;
    const double g2 = g.squaredNorm();
    if (!(g2 > 1e-12)) break;
    Config step = -(f / g2) * g;
    const double length = step.norm();
    if (length > max_step) step *= max_step / length;
    q = canonical(q + step);
    q.head<3>() = q.head<3>().cwiseMax(bounds.lo).cwiseMin(bounds.hi);
    f = oracle.clearance(q);
    ++steps;
  }
  if (stats) {
    stats->steps = steps;
    stats->final_clearance = f;
  }
  return q;
}

}  // namespace cmg
