#include "planner/exact_repair.h"

#include <omp.h>

#include <algorithm>
#include <chrono>

#include "planner/contact_extender.h"
#include "planner/exact_depth.h"
#include "planner/metric.h"

namespace cmg {

namespace {

struct PoseRepair {
  bool converged = false;  ///< no dense point deeper than the limit at q
  double depth = 0.0;      ///< the deepest dense point at q (0 if none is below the band)
};

// Moves q until no dense point is deeper than `limit` (< 0), aiming a little above it, and leaves
// q at the shallowest iterate: a correction on linearized rows can overshoot into a deeper pose,
// and a pose the corrections lift most of the way is still worth keeping.
PoseRepair repair_pose(const PreparedProblem& pp, const DensePoints& dense, Config& q, double limit,
                       double delta, int iterations, int sweeps) {
  // Constraints: every point below the halfway mark between contact and the limit, so points that
  // are fine now are not pushed in by the correction.
  const double band = 0.6 * limit, aim = limit + 0.05 * delta;
  std::vector<Contact> rows;
  PoseRepair best;
  best.depth = -INFINITY;
  Config best_q = q;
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
    if (deepest > best.depth) {
      best.depth = deepest;
      best_q = q;
    }
    if (deepest > limit || it == iterations) break;
    // Hildreth's sweeps rarely converge on a few hundred near-parallel rows, and in a squeeze
    // (no move lifts every point) they cannot; the capped answer still makes progress, and the
    // shallowest iterate is kept. (Measured on 08862: aiming lower once the QP is infeasible, or
    // stopping once progress stalls, repaired fewer poses: docs/planner.md.)
    bool feasible = false;
    const Config dq = least_norm_correction(rows, aim, feasible, sweeps);
    if (!dq.allFinite() || dq.isZero(0.0)) break;
    q = canonical(q + dq);
  }
  q = best_q;
  best.converged = best.depth > limit;
  return best;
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
  // Each pass works on the poses still below the limit, from where the last pass left them: a
  // move whose edge failed may certify once its neighbour has moved, and an unconverged pose
  // continues from its shallowest iterate.
  std::vector<double> after = before;
  enum class Outcome { kRepaired, kImproved, kUnconverged, kEdgeRejected };  // order of `counts`
  std::vector<Outcome> outcome(n, Outcome::kUnconverged);
  for (int pass = 0; pass < std::max(1, config.passes) && !flagged.empty(); ++pass) {
    ++s.passes;
    const int m = static_cast<int>(flagged.size());
    std::vector<Config> moved(m);
    std::vector<PoseRepair> result(m);
#pragma omp parallel for schedule(dynamic) num_threads(nt)
    for (int j = 0; j < m; ++j) {
      moved[j] = path[todo[flagged[j]]];
      result[j] = repair_pose(pp, dense, moved[j], limit, delta, config.iterations, config.sweeps);
    }
    // In path order, so each pose is checked against its final predecessor.
    std::vector<int> still;
    for (int j = 0; j < m; ++j) {
      const int k = flagged[j];
      const std::size_t i = todo[k];
      // Keep a move that gets above the limit, or that at least makes the pose shallower.
      const bool better = result[j].converged || result[j].depth > after[k];
      if (better && validity.edge_valid(path[i - 1], moved[j]) &&
          validity.edge_valid(moved[j], path[i + 1])) {
        path[i] = moved[j];
        after[k] = result[j].depth;
        outcome[k] = result[j].converged ? Outcome::kRepaired : Outcome::kImproved;
      } else if (outcome[k] != Outcome::kImproved) {  // an earlier pass's move stays
        outcome[k] = result[j].converged ? Outcome::kEdgeRejected : Outcome::kUnconverged;
      }
      // A pose the corrections could not make shallower would only repeat itself.
      if (outcome[k] != Outcome::kRepaired && better) still.push_back(k);
    }
    flagged = std::move(still);
  }
  std::size_t* const counts[] = {&s.repaired, &s.improved, &s.unconverged, &s.edges_rejected};
  for (int k = 0; k < n; ++k)
    if (before[k] < limit) ++*counts[static_cast<int>(outcome[k])];
  for (double a : after) s.worst_after = std::min(s.worst_after, a);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace cmg
