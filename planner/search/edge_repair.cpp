#include "planner/search/edge_repair.h"

namespace cmg {

bool repair_edge(const ContactExtender& extender, const Config& a, const Config& b, int depth,
                 std::vector<Config>& inserted, ExtendWorkspace& ws, ExtendStats& stats) {
  const StateValidity& sv = extender.validity();
  if (sv.edge_valid(a, b, &stats.edges)) return true;
  if (depth <= 0) return false;
  Config direction = chart_difference(a, b);
  const double length = direction.norm();
  if (!(length > 0)) return false;
  direction /= length;
  Config mid = interpolate(a, b, 0.5);
  if (!extender.retract(mid, ws, stats, &direction)) return false;
  const std::size_t mark = inserted.size();
  if (repair_edge(extender, a, mid, depth - 1, inserted, ws, stats)) {
    inserted.push_back(mid);
    if (repair_edge(extender, mid, b, depth - 1, inserted, ws, stats)) return true;
  }
  inserted.resize(mark);
  return false;
}

}  // namespace cmg
