#include "planner/postprocess/exact_repair.h"

#include <omp.h>

#include <algorithm>
#include <chrono>

#include "models/stop_flag.h"
#include "planner/geometry/exact_depth.h"
#include "planner/geometry/metric.h"
#include "planner/search/contact_extender.h"

namespace cmg {

namespace {

struct PoseRepair {
  bool converged = false;  ///< no dense point deeper than the limit at q
  double depth = 0.0;      ///< the deepest dense point at q (0 if none is below the band)
};

// Moves q until no dense point is deeper than `limit` (< 0), aiming a little above it, and leaves
// q at the shallowest iterate: a correction on linearized rows can overshoot into a deeper pose,
// and a pose the corrections lift most of the way is still worth keeping. With `max_move` > 0,
// an iterate farther than that (displacement) from the original q ends the corrections (off by
// default: the capped QP can walk a pose 0.07 along 08862's tunnel, but capping it left other
// poses beyond delta; the long edges it leaves are split instead, docs/experiments.md,
// "Exact repair of the written path").
PoseRepair repair_pose(const PreparedProblem& pp, const StateValidity& validity,
                       const DensePoints& dense, Config& q, double limit, double delta,
                       int iterations, int sweeps, double max_move) {
  const Config original = q;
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
    // stopping once progress stalls, repaired fewer poses: docs/experiments.md.)
    bool feasible = false;
    const Config dq = least_norm_correction(rows, aim, feasible, sweeps);
    if (!dq.allFinite() || dq.isZero(0.0)) break;
    const Config next = canonical(q + dq);
    if (max_move > 0 && validity.displacement(original, next) > max_move) break;
    q = next;
  }
  q = best_q;
  best.converged = best.depth > limit;
  return best;
}

// Bisection levels that split a span longer than ExactRepairConfig::max_edge (2^16 pieces).
constexpr int kMaxSplitLevels = 16;

enum class Outcome { kRepaired, kImproved, kUnconverged, kEdgeRejected };

struct RepairContext {
  const PreparedProblem& pp;
  const StateValidity& validity;
  const DensePoints& dense;
  const ExactRepairConfig& config;
  double limit, delta;
  double edge_limit;  ///< -edge_limit x delta
  int threads;
  const std::atomic<bool>* stop;  ///< set: finish no more poses (nullptr: never)
  bool stopped() const { return stop_requested(stop); }
};

// Repairs path[at[k]] for every k with depth[k] < limit, in passes; each pass works on the poses
// still below the limit, from where the last pass left them: a move whose edge failed may certify
// once its neighbour has moved, and an unconverged pose continues from its shallowest iterate.
// Updates depth[] to the poses' final depths and returns each one's outcome; counts the passes.
// `max_edge` > 0 also rejects a move that stretches an edge beyond it (displacement).
std::vector<Outcome> repair_poses(const RepairContext& x, std::vector<Config>& path,
                                  const std::vector<std::size_t>& at, std::vector<double>& depth,
                                  int& passes, double max_edge = 0.0) {
  auto short_enough = [&](const Config& a, const Config& b) {
    return !(max_edge > 0) || x.validity.displacement(a, b) <= max_edge;
  };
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
      if (x.stopped()) continue;
      moved[j] = path[at[flagged[j]]];
      result[j] = repair_pose(x.pp, x.validity, x.dense, moved[j], x.limit, x.delta,
                              x.config.iterations, x.config.sweeps, x.config.max_move * x.delta);
    }
    if (x.stopped()) break;  // this pass's moves are not all known: none is kept
    // In path order, so each pose is checked against its final predecessor.
    std::vector<int> still;
    for (int j = 0; j < m; ++j) {
      const int k = flagged[j];
      const std::size_t i = at[k];
      // Keep a move that gets above the limit, or that at least makes the pose shallower.
      const bool better = result[j].converged || result[j].depth > depth[k];
      if (better && short_enough(path[i - 1], moved[j]) && short_enough(moved[j], path[i + 1]) &&
          x.validity.edge_valid(path[i - 1], moved[j]) &&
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

struct EdgeScan {
  std::vector<std::pair<double, double>> inserts;  ///< (t, exact depth) of interpolants to insert
  double bound = INFINITY;    ///< lowest depth bound over the spans left open (INFINITY: certified)
  double deepest = INFINITY;  ///< lowest exact depth over the interpolants not inserted
  std::size_t evaluations = 0;
};

// Bisects the chart segment a -> b, whose ends have exact depths da and db, until every span is
// certified above edge_limit or reaches edge_levels (insert_levels with `insert`, a round that
// inserts poses). With `insert`, a span whose midpoint is below the limit is not bisected
// further: the midpoint becomes a pose and its edges are scanned again; and the midpoint of a
// span longer than max_edge always becomes a pose, so that the repaired path keeps the output
// resolution (a pose the repair moved far stretches its edges).
EdgeScan scan_edge(const RepairContext& x, const Config& a, const Config& b, double da, double db,
                   bool insert) {
  struct Span {
    double t0, t1, d0, d1;
    int level;
  };
  EdgeScan s;
  std::vector<Span> open{{0.0, 1.0, da, db, 0}};
  while (!open.empty()) {
    const Span sp = open.back();
    open.pop_back();
    // Every dense point's signed distance is 1-Lipschitz in its position, and no point moves
    // more than L along the span, so depth(t) >= max(d0 - t L, d1 - (1 - t) L) >= the bound.
    const double L = x.validity.displacement(interpolate(a, b, sp.t0), interpolate(a, b, sp.t1));
    const double bound = 0.5 * (sp.d0 + sp.d1 - L);
    const bool too_long =
        insert && x.config.max_edge > 0 && L > x.config.max_edge && sp.level < kMaxSplitLevels;
    if (!too_long && bound >= x.edge_limit) continue;
    if (!too_long && sp.level >= (insert ? x.config.insert_levels : x.config.edge_levels)) {
      s.bound = std::min(s.bound, bound);
      continue;
    }
    const double tm = 0.5 * (sp.t0 + sp.t1);
    const double dm = exact_depth(x.pp, x.dense, interpolate(a, b, tm)).depth;
    ++s.evaluations;
    if (too_long) {
      s.inserts.emplace_back(tm, dm);
    } else if (insert && dm < x.limit) {
      s.inserts.emplace_back(tm, dm);  // its edges are scanned again, so no bound here
      continue;
    } else {
      s.deepest = std::min(s.deepest, dm);  // stays an interpolant of this edge
    }
    open.push_back({tm, sp.t1, dm, sp.d1, sp.level + 1});
    open.push_back({sp.t0, tm, sp.d0, dm, sp.level + 1});
  }
  std::sort(s.inserts.begin(), s.inserts.end());
  return s;
}

// The edge scans (ExactRepairConfig::midpoint_rounds). `exact[i]`: pose i's exact depth, NaN
// where not measured yet; `pending[i]`: edge i -> i + 1 still to be scanned. Each round scans
// the pending edges, inserts the interpolants found below the limit and the pieces of edges
// longer than max_edge, and repairs the deep ones; their edges are pending in the next round. A
// last scan after the last round only certifies.
void scan_edges(const RepairContext& x, std::vector<Config>& path, std::vector<double>& exact,
                std::vector<char>& pending, ExactRepairStats& s) {
  std::vector<double> bound(path.size(), INFINITY);  // per edge, of its last scan
  std::vector<double> deep(path.size(), INFINITY);  // per edge: its last scan's deepest interpolant
  for (int round = 0; round <= std::max(0, x.config.midpoint_rounds); ++round) {
    std::vector<std::size_t> edges;
    for (std::size_t i = 0; i + 1 < path.size(); ++i)
      if (pending[i]) edges.push_back(i);
    if (edges.empty()) break;
    const int ne = static_cast<int>(edges.size());
    // Ends not measured yet (a shallow neighbour of a deep pose).
    std::vector<std::size_t> ends;
    for (const std::size_t i : edges)
      for (const std::size_t j : {i, i + 1})
        if (std::isnan(exact[j]) && (ends.empty() || ends.back() != j)) ends.push_back(j);
    const int nj = static_cast<int>(ends.size());
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
    for (int k = 0; k < nj; ++k)
      if (!x.stopped()) exact[ends[k]] = exact_depth(x.pp, x.dense, path[ends[k]]).depth;
    if (x.stopped()) return;
    const bool insert = round < x.config.midpoint_rounds;
    std::vector<EdgeScan> scan(ne);
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
    for (int e = 0; e < ne; ++e) {
      if (x.stopped()) continue;
      const std::size_t i = edges[e];
      scan[e] = scan_edge(x, path[i], path[i + 1], exact[i], exact[i + 1], insert);
    }
    if (x.stopped()) return;
    s.edges_scanned += edges.size();
    s.midpoints_checked += nj;
    for (const EdgeScan& sc : scan) s.midpoints_checked += sc.evaluations;
    std::vector<Config> out;
    std::vector<double> out_exact, out_bound, out_deep;
    std::vector<char> out_pending;
    std::vector<std::size_t> at;
    std::vector<double> depth;
    for (std::size_t i = 0, e = 0; i < path.size(); ++i) {
      out.push_back(path[i]);
      out_exact.push_back(exact[i]);
      out_pending.push_back(0);
      out_bound.push_back(bound[i]);
      out_deep.push_back(deep[i]);
      if (e >= edges.size() || edges[e] != i) continue;
      const EdgeScan& sc = scan[e++];
      out_bound.back() = sc.bound;
      out_deep.back() = sc.deepest;
      if (!insert || sc.inserts.empty()) continue;
      out_pending.back() = 1;
      for (const auto& [t, d] : sc.inserts) {
        at.push_back(out.size());
        depth.push_back(d);
        out.push_back(interpolate(path[i], path[i + 1], t));
        out_exact.push_back(d);
        out_pending.push_back(1);
        out_bound.push_back(INFINITY);
        out_deep.push_back(INFINITY);
      }
    }
    path = std::move(out);
    exact = std::move(out_exact);
    pending = std::move(out_pending);
    bound = std::move(out_bound);
    deep = std::move(out_deep);
    if (at.empty()) break;
    const std::vector<double> before = depth;
    // The last round's moves are not scanned again for splits: they must keep the edges short.
    const bool last = round + 1 == x.config.midpoint_rounds;
    const std::vector<Outcome> outcome =
        repair_poses(x, path, at, depth, s.passes, last ? 2.0 * x.config.max_edge : 0.0);
    if (x.stopped()) return;
    for (std::size_t k = 0; k < at.size(); ++k) {
      exact[at[k]] = depth[k];
      if (!(before[k] < x.limit)) {  // inserted for the output resolution only
        ++s.resolution_inserted;
        continue;
      }
      ++s.midpoints_inserted;
      s.worst_before = std::min(s.worst_before, before[k]);
      s.midpoints_repaired += outcome[k] == Outcome::kRepaired;
      s.worst_after = std::min(s.worst_after, depth[k]);
    }
  }
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    s.deepest_interpolant = std::min(s.deepest_interpolant, deep[i]);
    if (std::isfinite(bound[i])) {
      ++s.edges_uncertified;
      s.edge_bound = std::min(s.edge_bound, bound[i]);
    }
  }
}

}  // namespace

double lift_exact_depth(const PreparedProblem& pp, const StateValidity& validity,
                        const DensePoints& dense, Config& q, double depth, double limit,
                        int evaluations, double grid_floor, double max_move, const Config& origin) {
  const double delta = validity.delta();
  int used = 0;
  for (double h = 2.0 * delta; h >= delta / 64 && used < evaluations && !(depth > limit);) {
    bool moved = false;
    for (int k = 0; k < 12 && used < evaluations && !(depth > limit); ++k) {
      Config c = q;
      c[k / 2] += (k % 2 ? -h : h);
      c = canonical(c);
      if (max_move > 0 && validity.displacement(origin, c) > max_move) continue;
      if (!(validity.clearance(c) > grid_floor)) continue;
      ++used;
      const double d = exact_depth(pp, dense, c).depth;
      if (d > depth) {
        depth = d;
        q = c;
        moved = true;
      }
    }
    if (!moved) h *= 0.5;
  }
  return depth;
}

ExactRepairStats repair_exact_depth(const PreparedProblem& pp, const StateValidity& validity,
                                    std::vector<Config>& path, const ExactRepairConfig& config,
                                    int threads, const std::atomic<bool>* stop) {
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
  const RepairContext x{pp,
                        validity,
                        dense,
                        config,
                        limit,
                        delta,
                        -config.edge_limit * delta,
                        threads > 0 ? threads : omp_get_max_threads(),
                        stop};
  const int n = static_cast<int>(todo.size());
  std::vector<double> depth(n);
#pragma omp parallel for schedule(dynamic) num_threads(x.threads)
  for (int k = 0; k < n; ++k)
    if (!x.stopped()) depth[k] = exact_depth(pp, dense, path[todo[k]]).depth;
  auto finish = [&] {
    s.interrupted = x.stopped();
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return s;
  };
  if (x.stopped()) return finish();
  const std::vector<double> before = depth;
  for (int k = 0; k < n; ++k) {
    s.worst_before = std::min(s.worst_before, before[k]);
    s.flagged += before[k] < limit;
  }
  const std::vector<Outcome> outcome = repair_poses(x, path, todo, depth, s.passes);
  if (x.stopped()) return finish();
  std::size_t* const counts[] = {&s.repaired, &s.improved, &s.unconverged, &s.edges_rejected};
  for (int k = 0; k < n; ++k)
    if (before[k] < limit) ++*counts[static_cast<int>(outcome[k])];
  for (const double d : depth) s.worst_after = std::min(s.worst_after, d);
  // The interpolation between two poses within the limit can still dip below it where the grid
  // reads shallow (11356: 1.08 delta between poses at 0.85 and 0.89): the edges with a deep end
  // are scanned, and the deep interpolants become poses of their own and are repaired.
  std::vector<double> exact(path.size(), NAN);
  for (int k = 0; k < n; ++k) exact[todo[k]] = depth[k];
  std::vector<char> pending(path.size(), 0);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) pending[i] = deep[i] || deep[i + 1];
  scan_edges(x, path, exact, pending, s);
  return finish();
}

}  // namespace cmg
