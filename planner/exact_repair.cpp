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

enum class Outcome { kRepaired, kImproved, kUnconverged, kEdgeRejected };

struct RepairContext {
  const PreparedProblem& pp;
  const StateValidity& validity;
  const DensePoints& dense;
  const ExactRepairConfig& config;
  double limit, delta;
  int threads;
};

// Repairs path[at[k]] for every k with depth[k] < limit, in passes; each pass works on the poses
// still below the limit, from where the last pass left them: a move whose edge failed may certify
// once its neighbour has moved, and an unconverged pose continues from its shallowest iterate.
// Updates depth[] to the poses' final depths and returns each one's outcome; counts the passes.
std::vector<Outcome> repair_poses(const RepairContext& x, std::vector<Config>& path,
                                  const std::vector<std::size_t>& at, std::vector<double>& depth,
                                  int& passes) {
  const int n = static_cast<int>(at.size());
  std::vector<Outcome> outcome(n, Outcome::kUnconverged);
  std::vector<int> flagged;
  for (int k = 0; k < n; ++k)
    if (depth[k] < x.limit) flagged.push_back(k);
  for (int pass = 0; pass < std::max(1, x.config.passes) && !flagged.empty(); ++pass) {
    passes = std::max(passes, pass + 1);
    const int m = static_cast<int>(flagged.size());
    std::vector<Config> moved(m);
    std::vector<PoseRepair> result(m);
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
    for (int j = 0; j < m; ++j) {
      moved[j] = path[at[flagged[j]]];
      result[j] = repair_pose(x.pp, x.dense, moved[j], x.limit, x.delta, x.config.iterations,
                              x.config.sweeps);
    }
    // In path order, so each pose is checked against its final predecessor.
    std::vector<int> still;
    for (int j = 0; j < m; ++j) {
      const int k = flagged[j];
      const std::size_t i = at[k];
      // Keep a move that gets above the limit, or that at least makes the pose shallower.
      const bool better = result[j].converged || result[j].depth > depth[k];
      if (better && x.validity.edge_valid(path[i - 1], moved[j]) &&
          x.validity.edge_valid(moved[j], path[i + 1])) {
        path[i] = moved[j];
        depth[k] = result[j].depth;
        outcome[k] = result[j].converged ? Outcome::kRepaired : Outcome::kImproved;
      } else if (outcome[k] != Outcome::kImproved) {  // an earlier pass's move stays
        outcome[k] = result[j].converged ? Outcome::kEdgeRejected : Outcome::kUnconverged;
      }
      // A pose the corrections could not make shallower would only repeat itself.
      if (outcome[k] != Outcome::kRepaired && better) still.push_back(k);
    }
    flagged = std::move(still);
  }
  return outcome;
}

// Inserts the midpoint of every edge with a deep end whose exact depth is below the limit, and
// repairs those; returns how many were inserted. `deep[i]`: pose i is deep on the grid (updated).
std::size_t repair_midpoints(const RepairContext& x, std::vector<Config>& path,
                             std::vector<char>& deep, ExactRepairStats& s) {
  std::vector<std::size_t> edges;
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    if (deep[i] || deep[i + 1]) edges.push_back(i);
  const int ne = static_cast<int>(edges.size());
  std::vector<Config> mid(ne);
  std::vector<double> mid_depth(ne);
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
  for (int e = 0; e < ne; ++e) {
    mid[e] = interpolate(path[edges[e]], path[edges[e] + 1], 0.5);
    mid_depth[e] = exact_depth(x.pp, x.dense, mid[e]).depth;
  }
  s.midpoints_checked += edges.size();
  std::vector<Config> out;
  std::vector<char> out_deep;
  std::vector<std::size_t> at;
  std::vector<double> depth;
  for (std::size_t i = 0, e = 0; i < path.size(); ++i) {
    out.push_back(path[i]);
    out_deep.push_back(deep[i]);
    if (e < edges.size() && edges[e] == i) {
      if (mid_depth[e] < x.limit) {
        at.push_back(out.size());
        depth.push_back(mid_depth[e]);
        out.push_back(mid[e]);
        out_deep.push_back(1);
      }
      ++e;
    }
  }
  if (at.empty()) return 0;
  path = std::move(out);
  deep = std::move(out_deep);
  s.midpoints_inserted += at.size();
  for (const double d : depth) s.worst_before = std::min(s.worst_before, d);
  const std::vector<Outcome> outcome = repair_poses(x, path, at, depth, s.passes);
  for (std::size_t k = 0; k < at.size(); ++k) {
    s.midpoints_repaired += outcome[k] == Outcome::kRepaired;
    s.worst_after = std::min(s.worst_after, depth[k]);
  }
  return at.size();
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
  std::vector<char> deep(path.size(), 0);
  for (std::size_t i = 1; i + 1 < path.size(); ++i)
    if (validity.clearance(path[i]) < -config.measure.check_below * delta) {
      todo.push_back(i);
      deep[i] = 1;
    }
  s.poses_checked = todo.size();
  if (todo.empty()) return s;
  const DensePoints dense = dense_points(pp, config.measure.area_samples, 201);
  const RepairContext x{
      pp, validity, dense, config, limit, delta, threads > 0 ? threads : omp_get_max_threads()};
  const int n = static_cast<int>(todo.size());
  std::vector<double> depth(n);
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
  for (int k = 0; k < n; ++k) depth[k] = exact_depth(pp, dense, path[todo[k]]).depth;
  const std::vector<double> before = depth;
  for (int k = 0; k < n; ++k) {
    s.worst_before = std::min(s.worst_before, before[k]);
    s.flagged += before[k] < limit;
  }
  const std::vector<Outcome> outcome = repair_poses(x, path, todo, depth, s.passes);
  std::size_t* const counts[] = {&s.repaired, &s.improved, &s.unconverged, &s.edges_rejected};
  for (int k = 0; k < n; ++k)
    if (before[k] < limit) ++*counts[static_cast<int>(outcome[k])];
  for (const double d : depth) s.worst_after = std::min(s.worst_after, d);
  // The interpolation between two poses within the limit can still dip below it where the grid
  // reads shallow (11356: 1.08 delta between poses at 0.85 and 0.89); midpoints of the deep
  // edges are measured, and the deep ones become poses of their own and are repaired.
  for (int round = 0; round < config.midpoint_rounds; ++round)
    if (repair_midpoints(x, path, deep, s) == 0) break;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace cmg
