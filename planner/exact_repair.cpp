#include "planner/exact_repair.h"

#include <omp.h>

#include <algorithm>
#include <chrono>

#include "planner/contact_extender.h"
#include "planner/exact_depth.h"
#include "planner/metric.h"

namespace cmg {

namespace {

// Moves q until no dense point is deeper than `limit` (< 0), aiming a little above it; false
// when the corrections do not get there.
bool repair_pose(const PreparedProblem& pp, const DensePoints& dense, Config& q, double limit,
                 double delta, int iterations) {
  // Constraints: every point below the halfway mark between contact and the limit, so points that
  // are fine now are not pushed in by the correction.
  const double band = 0.6 * limit, aim = limit + 0.05 * delta;
  std::vector<Contact> rows;
  for (int it = 0; it <= iterations; ++it) {
    const std::vector<ExactContact> contacts = exact_contacts(pp, dense, q, band);
    double deepest = 0.0;
    rows.clear();
    for (const ExactContact& c : contacts) {
      deepest = std::min(deepest, c.depth);
      Contact row;
      row.distance = static_cast<float>(c.depth);
      row.row = c.row;
      rows.push_back(row);
    }
    if (deepest > limit) return true;
    if (it == iterations) break;
    bool feasible = false;
    const Config dq = least_norm_correction(rows, aim, feasible);
    if (!dq.allFinite() || dq.isZero(0.0)) break;
    q = canonical(q + dq);
  }
  return false;
}

}  // namespace

ExactRepairStats repair_exact_depth(const PreparedProblem& pp, const StateValidity& validity,
                                    std::vector<Config>& path, const ExactRepairConfig& config,
                                    int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  ExactRepairStats s;
  if (!(config.target > 0) || config.measure.area_samples <= 0 || path.size() < 3) return s;
  const double delta = validity.delta(), limit = -config.target * delta;
  std::vector<std::size_t> todo;
  for (std::size_t i = 1; i + 1 < path.size(); ++i)
    if (validity.clearance(path[i]) < -config.measure.check_below * delta) todo.push_back(i);
  s.poses_checked = todo.size();
  if (todo.empty()) return s;
  const DensePoints dense = dense_points(pp, config.measure.area_samples, 201);
  const int n = static_cast<int>(todo.size());
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  std::vector<double> before(n);
#pragma omp parallel for schedule(dynamic) num_threads(nt)
  for (int k = 0; k < n; ++k) before[k] = exact_depth(pp, dense, path[todo[k]]).depth;
  std::vector<int> flagged;
  for (int k = 0; k < n; ++k) {
    s.worst_before = std::min(s.worst_before, before[k]);
    if (before[k] < limit) flagged.push_back(k);
  }
  s.flagged = flagged.size();
  const int m = static_cast<int>(flagged.size());
  std::vector<Config> moved(m);
  std::vector<char> ok(m, 0);
  std::vector<double> moved_depth(m, 0.0);
#pragma omp parallel for schedule(dynamic) num_threads(nt)
  for (int j = 0; j < m; ++j) {
    moved[j] = path[todo[flagged[j]]];
    ok[j] = repair_pose(pp, dense, moved[j], limit, delta, config.iterations);
    if (ok[j]) moved_depth[j] = exact_depth(pp, dense, moved[j]).depth;
  }
  // In path order, so each pose is checked against its final predecessor.
  std::vector<double> after = before;
  for (int j = 0; j < m; ++j) {
    const std::size_t i = todo[flagged[j]];
    if (!ok[j]) {
      ++s.unconverged;
      continue;
    }
    if (!validity.edge_valid(path[i - 1], moved[j]) ||
        !validity.edge_valid(moved[j], path[i + 1])) {
      ++s.edges_rejected;
      continue;
    }
    path[i] = moved[j];
    ++s.repaired;
    after[flagged[j]] = moved_depth[j];
  }
  for (double a : after) s.worst_after = std::min(s.worst_after, a);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace cmg
