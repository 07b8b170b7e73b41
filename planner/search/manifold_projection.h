#pragma once
// Moves a chart point onto the contact manifold F(q) = 0 ("critical manifold" of the CMG-RRT
// paper) by Newton steps on the sample that attains F: the subdivision sampler's boxes only
// bound the manifold to within D/2, which on the benchmark parts stays larger than their
// clearances (docs/planner.md, "Subdivision sampler"), so a box sample is then carried the rest
// of the way.
#include <vector>

#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/metric.h"

namespace cmg {

struct ManifoldProjectionStats {
  int steps = 0;                 ///< Newton steps taken
  double final_clearance = 0.0;  ///< F at the returned point (forward direction)
};

/// Up to `max_steps` Newton steps q <- q - F(q) g / |g|^2, with g the chart gradient of the
/// sample that attains F (forward direction: moving samples in the static grid, the paper's F),
/// each step at most `max_step` long (d_C); stops once |F| < `tolerance`. Translation stays in
/// `bounds`; angles are canonical. `scratch` is reused between calls.
Config project_to_manifold(const ClearanceOracle& oracle, const Config& q, int max_steps,
                           double tolerance, double max_step, const ChartBounds& bounds,
                           std::vector<Contact>& scratch, ManifoldProjectionStats* stats = nullptr);

}  // namespace cmg
