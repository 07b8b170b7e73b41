#include "planner/search/state_validity.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace cmg {

StateValidity::StateValidity(const ClearanceOracle& oracle) : oracle_(oracle) {
  for (const auto& p : oracle.moving_samples().points())
    moving_radius_ = std::max(moving_radius_, static_cast<double>(p.norm()));
  lipschitz_ = oracle.static_sdf().lipschitz();
  if (oracle.has_reverse()) {
    for (const auto& p : oracle.reverse_samples().points())
      static_radius_ = std::max(static_radius_, static_cast<double>(p.norm()));
    lipschitz_ = std::max(lipschitz_, oracle.moving_sdf().lipschitz());
    moving_eps_ = std::sqrt(3.0) * oracle.moving_sdf().spacing() + 1e-6;
  }
  lipschitz_ *= 1.0001;  // float evaluation slack
}

Eigen::Isometry3d StateValidity::oracle_pose(const Config& q) const {
  Eigen::Isometry3d t = config_to_isometry(q);
  t.linear() = frame_.transpose() * t.linear();
  t.translation() = frame_.transpose() * t.translation();
  return t;
}

bool StateValidity::valid(const Config& q) const {
  return oracle_.is_valid(oracle_pose(q));
}

double StateValidity::clearance(const Config& q) const {
  return oracle_.combined_clearance(oracle_pose(q));
}

double StateValidity::displacement(const Config& a, const Config& b) const {
  double r = moving_radius_;
  if (static_radius_ > 0) {
    // A static sample x seen from the moving frame, y = R^T (x - t), moves by at most
    // |dt| + |x - t| * (sum of angles). Only samples with |x - t_a| <= r_m + eps_m + |dt| can
    // reach the moving part (its grid reads >= |y| - r_m - eps_m), and along the segment those
    // stay within r_m + eps_m + 2 |dt| of the moving origin: that radius bounds their motion.
    const double dt = (b.head<3>() - a.head<3>()).norm();
    r = std::max(r, std::min(moving_radius_ + moving_eps_ + 2.0 * dt,
                             static_radius_ + std::max(a.head<3>().norm(), b.head<3>().norm())));
  }
  return displacement_bound(a, b, r);
}

bool StateValidity::edge_valid(const Config& a, const Config& b, EdgeCheckStats* stats) const {
  if (stats) ++stats->edges;
  const Config d = chart_difference(a, b);
  const double dt = d.head<3>().norm();
  const double dtheta = rotation_travel_bound(d[3], d[4], d[5]);
  // The ends exactly (interpolate's wrapping can move them by an ulp): the next step's edge then
  // starts at the very pose this one ends at, and the oracle reuses its values there.
  auto pose_at = [&](double t) {
    return oracle_pose(t <= 0.0 ? a : t >= 1.0 ? b : interpolate(a, b, t));
  };
  const std::uint64_t before = oracle_counters().queries;
  bool ok = true;
  // Long edges (most are goal connections through the other part) are probed first: single
  // configurations in bisection order (t = 1/2, 1/4, 3/4, 1/8, ...) with the early-exit validity
  // query, about one per probe_spacing of displacement. An invalid one makes the certificate
  // fail as well, so the answer is the same; the certificate, which settles the edge from its
  // start onwards, is then spent only on edges that no probe refuted.
  const double disp = displacement(a, b);
  if (probe_spacing > 0.0 && disp > 2.0 * probe_spacing) {
    int denominator = 2;
    while (denominator < disp / probe_spacing && denominator < (1 << 20)) denominator *= 2;
    for (int level = 2; level <= denominator && ok; level *= 2)
      for (int k = 1; k < level && ok; k += 2)
        ok = oracle_.is_valid(pose_at(static_cast<double>(k) / level));
  }
  if (ok) ok = oracle_.certify_motion(pose_at, dt, dtheta, resolution);
  if (stats) stats->checks += oracle_counters().queries - before;
  return ok;
}

}  // namespace cmg
