#include "planner/state_validity.h"

#include <algorithm>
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
  }
  lipschitz_ *= 1.0001;  // float evaluation slack
}

Eigen::Isometry3d StateValidity::oracle_pose(const Config& q) const {
  Eigen::Isometry3d t = config_to_isometry(q);
  t.linear() = frame_.transpose() * t.linear();
  t.translation() = frame_.transpose() * t.translation();
  return t;
}

bool StateValidity::valid(const Config& q) const { return oracle_.is_valid(oracle_pose(q)); }

bool StateValidity::above(const Config& q, double threshold) const {
  return oracle_.is_above(oracle_pose(q), threshold);
}

double StateValidity::clearance(const Config& q) const {
  return oracle_.combined_clearance(oracle_pose(q));
}

double StateValidity::displacement(const Config& a, const Config& b) const {
  double r = moving_radius_;
  if (static_radius_ > 0) {
    // A static sample x seen from the moving frame moves by |dt| + |x - t| * (sum of angles).
    r = std::max(r, static_radius_ + std::max(a.head<3>().norm(), b.head<3>().norm()));
  }
  return displacement_bound(a, b, r);
}

bool StateValidity::edge_valid(const Config& a, const Config& b, EdgeCheckStats* stats) const {
  if (stats) ++stats->edges;
  std::uint64_t checks = 0;
  struct Segment {
    Config a, b;
  };
  std::deque<Segment> queue{{a, b}};
  bool ok = true;
  while (!queue.empty() && ok) {
    const Segment s = queue.front();
    queue.pop_front();
    const double disp = displacement(s.a, s.b);
    const double threshold = -delta() + lipschitz_ * disp * 0.5;
    checks += 2;
    if (above(s.a, threshold) && above(s.b, threshold)) continue;
    if (disp < resolution) {
      ok = false;
      break;
    }
    const Config mid = interpolate(s.a, s.b, 0.5);
    ++checks;
    if (!valid(mid)) {
      ok = false;
      break;
    }
    queue.push_back({s.a, mid});
    queue.push_back({mid, s.b});
  }
  if (stats) stats->checks += checks;
  return ok;
}

}  // namespace cmg
