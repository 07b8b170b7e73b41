#pragma once
// Exact repair of a planned path: the planner's F(q) reads a grid that can err above the true
// point depth by O(h) at kinks of the distance field (docs/oracle.md, "Grid error against exact
// depth"), so a path valid on the grid can reach slightly beyond delta on the real meshes. This
// post-processing step measures each pose with exact point depth (planner/geometry/exact_depth.h)
// and moves the ones deeper than target x delta by least-norm corrections on their exact contacts.
// A moved pose is kept only if both its edges still certify on the grid, so the path stays a
// valid planner path; the report's dense re-validation and exact check run afterwards.
#include <atomic>
#include <cmath>
#include <cstddef>
#include <vector>

#include "planner/geometry/configuration.h"
#include "planner/geometry/exact_depth.h"
#include "planner/geometry/problem_setup.h"
#include "planner/search/state_validity.h"

namespace cmg {

struct ExactRepairConfig {
  double target = 0.9;  ///< repair poses whose exact depth is below -target x delta; 0 = off
  /// Corrections per pose. The QP of a pose with a few hundred exact contacts rarely converges
  /// (Hildreth's budget), so each correction lifts it only part of the way: 8 left 6 of 07631
  /// seed 2's 106 flagged poses at up to 1.2 delta; 32 repairs them all (docs/experiments.md).
  int iterations = 32;
  /// Dual-ascent sweeps per correction (least_norm_correction). 40, the retraction's, leaves
  /// each correction of a pose with a few hundred exact contacts far from converged.
  int sweeps = 400;
  /// How far a pose may move (displacement bound from where it was, x delta; 0 = no limit).
  /// Off by default: on 08862 a 2 delta cap left poses beyond delta that longer moves lift
  /// (docs/experiments.md); the stretched edges are split instead (max_edge).
  double max_move = 0.0;
  /// The output resolution (max displacement between poses, normalized; 0 = none): the edge
  /// scan splits longer edges, which poses the repair moved far leave behind. `cmg plan` sets
  /// it to --output-resolution.
  double max_edge = 0.01;
  /// Passes over the poses still below the limit, each continuing from the last one's poses.
  int passes = 3;
  /// Rounds of edge scans that insert poses: every edge with a deep end is bisected to
  /// insert_levels, an interpolant found below the limit is inserted into the path as a pose of
  /// its own and repaired, an edge longer than max_edge is split, and the next round scans the
  /// new poses' edges. A last scan, to edge_levels, only certifies. In the last round a move must
  /// keep both its edges within 2 x max_edge, since nothing splits them afterwards. 0 = scan only.
  int midpoint_rounds = 2;
  /// Bisection levels of a round that inserts: 1 = each edge's midpoint (commit 2079948).
  /// Deeper scans insert many more deep interpolants, and moving them makes new dips: on 08862
  /// 6 rounds of 6-level scans failed replay on 3 of 6 paths, each at one pose by 0.2-0.7 %.
  int insert_levels = 1;
  /// Bisection levels of the final, certifying scan per edge (2^levels spans at most); an edge
  /// still above its bound then stays uncertified (counted, not an error: the grid certified it).
  int edge_levels = 6;
  /// The exact depth the edge scan certifies against, x delta. Below 1 leaves room for the
  /// replay's own point samples and its slerp interpolation between the written poses.
  double edge_limit = 0.98;
  /// Which poses are measured and with how many points (the exact check's settings; the repair's
  /// own points use seeds 201/202, not the check's).
  ExactPathConfig measure;
};

struct ExactRepairStats {
  std::size_t poses_checked = 0;  ///< measured exactly
  std::size_t flagged = 0;        ///< deeper than target x delta
  // Every flagged pose ends in exactly one of these four (after the last pass).
  std::size_t repaired = 0;             ///< moved to above it, edges still certified
  std::size_t improved = 0;             ///< moved to a shallower pose, still below it
  std::size_t unconverged = 0;          ///< not moved: no shallower pose, or its edges failed
  std::size_t edges_rejected = 0;       ///< not moved: its move got above it, but an edge failed
  int passes = 0;                       ///< passes run (the most of any group of poses)
  std::size_t midpoints_checked = 0;    ///< interpolants measured by the edge scans, all rounds
  std::size_t midpoints_inserted = 0;   ///< of those, below the limit: inserted and repaired
  std::size_t midpoints_repaired = 0;   ///< of those, moved above the limit
  std::size_t resolution_inserted = 0;  ///< interpolants inserted to split edges over max_edge
  std::size_t edges_scanned = 0;        ///< edge scans, over all rounds
  /// Edges of the final path with a deep end that the last scan left uncertified, and the
  /// lowest exact-depth bound over them (normalized; INFINITY if none).
  std::size_t edges_uncertified = 0;
  double edge_bound = INFINITY;
  /// The lowest exact depth measured at an interpolant of the final path's edges by their last
  /// scan (normalized, negative = penetration; INFINITY if none). Below -delta, the path is
  /// beyond delta between its poses although every pose may be within it.
  double deepest_interpolant = INFINITY;
  double worst_before = INFINITY;  ///< lowest exact depth over the checked poses and midpoints
  double worst_after = INFINITY;   ///< the same after the repair (repair's own points)
  /// Stopped by the caller's flag: the counts are of the work done, the path is the last
  /// complete pass's (still valid on the grid, not fully repaired).
  bool interrupted = false;
  double seconds = 0.0;
};

/// Derivative-free ascent of the exact depth from q, whose depth is `depth`: compass steps along
/// the six chart axes of 2 delta (translation; radians for the rotations, the moving part being
/// of radius about 1 in normalized units), halved down to delta / 64, until the depth exceeds
/// `limit` or `evaluations` exact depths are spent. Only poses whose grid clearance exceeds
/// `grid_floor` are evaluated, and with `max_move` > 0 only poses within that displacement of
/// `origin`. Leaves q at the best pose found and returns its depth. A diagnostic (bench_path_depth
/// --lift: how far a deep pose is from a shallower one); the repair does not use it, since in a
/// squeeze the lifts it finds are too far to keep the neighbouring edges (docs/experiments.md).
double lift_exact_depth(const PreparedProblem& pp, const StateValidity& validity,
                        const DensePoints& dense, Config& q, double depth, double limit,
                        int evaluations, double grid_floor, double max_move, const Config& origin);

/// Repairs `path` (chart configurations in the frame of `validity`, which must be the oracle's
/// own, i.e. identity) in place. The first and last poses are never moved. Parallel over poses
/// (OpenMP, `threads`; 0 = all cores); the result does not depend on the thread count. Once
/// `stop` is set (Ctrl-C) no pose is started and the path keeps its last complete pass.
ExactRepairStats repair_exact_depth(const PreparedProblem& pp, const StateValidity& validity,
                                    std::vector<Config>& path, const ExactRepairConfig& config,
                                    int threads = 0, const std::atomic<bool>* stop = nullptr);

}  // namespace cmg
