#pragma once
// CMG-RRT (paper Algorithm 1) and its baselines over one clearance oracle:
//   cmg   - subdivision sampler + contact-aware extension + random rotations; with
//           sampler "uniform" the ablation that samples uniformly (same extension)
//   trrrt - TR-RRT as published: uniform sampling + its own extension (equality projection,
//           Adam retraction, K-means clustering: the defaults `cmg plan` resolves for it)
//   rrt   - uniform sampling + straight steps
// Exploration runs in rounds of `batch` extensions computed in parallel against the frozen tree
// and inserted in order, so results depend on the seed and batch size, not on the thread count.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "planner/search/contact_extender.h"
#include "planner/search/disassembly_test.h"
#include "planner/search/subdivision_sampler.h"

namespace cmg {

/// Integer values match OMPL's PlannerStatus so benchmark logs can carry them as is.
enum class PlanStatus : int {
  kUnknown = 0,
  kInvalidStart = 1,
  kInvalidGoal = 2,
  kTimeout = 4,
  kApproximate = 5,
  kExactSolution = 6,
  kCrash = 7,
  kAbort = 8,  ///< interrupted (Ctrl-C)
};
const char* to_string(PlanStatus s);

struct PlannerConfig {
  std::string planner = "cmg";  ///< cmg | trrrt | rrt
  /// cmg: "subdivision" (the paper's boxes) or "uniform" (the ablation: uniform samples, the
  /// same extension); trrrt and rrt always sample uniformly.
  std::string sampler = "subdivision";
  double time_limit = 600.0;         ///< seconds of search (refine included)
  std::uint64_t max_iterations = 0;  ///< extensions; 0 = no limit
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0 = all cores
  int batch = 8;    ///< extensions per parallel round
  ExtendConfig extend;
  int initial_refines = 12;     ///< Refine calls before the search (cmg)
  double refine_factor = 10.0;  ///< refine when refine work * factor < expansion work
  /// cmg: keep a child box iff |F(centre)| < refine_scale * D/2 (1 = the paper's rule; smaller
  /// prunes harder than the Lipschitz-safe bound, concentrating samples near contact).
  double refine_scale = 1.0;
  int rotation_interval = 100;  ///< N_rot: extensions between random rotations; 0 = off
  /// The chart in which nearest nodes are found: "current" (the rotated frame the extension
  /// steps in; every rotation re-expresses the neighbour index, O(nodes)), "oracle" (the
  /// frame of the boxes; a rotation costs nothing, which pays on trees of millions of nodes) or
  /// "auto": current until the tree holds neighbor_switch nodes, oracle from the next rotation
  /// on (re-expressing 2^19 nodes costs about as much as 5 of the 100 extensions between two
  /// rotations; on Elk's 2.8M-node trees the rotations took over a quarter of the time).
  std::string neighbor_frame = "auto";
  std::size_t neighbor_switch = std::size_t{1} << 19;  ///< "auto": nodes at which it switches
  /// Translation box half-width (normalized units) of the samples and of cmg's root box.
  /// `cmg plan` resolves its default "auto" with auto_workspace().
  double workspace = 1.0;
  /// An axis-aligned translation box (normalized units, oracle frame) that replaces the cube
  /// +-workspace when set: `cmg plan` sets it from an OMPL.app problem's volume
  /// (NormalizedProblem::centroid_bounds) unless --workspace is given.
  std::optional<ChartBounds> workspace_box;
  double goal_bias = 0.0;         ///< probability that a sample is the goal itself
  double uniform_fraction = 0.0;  ///< cmg: probability of a uniform instead of a box sample
  /// Probability that an extension starts from a node of a thinly filled translation cell
  /// (planner/search/sparse_cells.h) toward a target near it, instead of from the nearest node of a
  /// sample (cmg, trrrt, rrt); 0 = off (the paper).
  double local_fraction = 0.0;
  double local_cell = 0.05;    ///< edge of those cells (normalized units)
  double local_radius = 0.05;  ///< standard deviation of the target around the node (chart)
  /// cmg: "chart" (the paper: uniform in the chart coordinates of a box) or "haar" (boxes and
  /// points uniform under translation x Haar rotation, like trrrt's samples).
  std::string box_measure = "chart";
  /// cmg: Newton steps that carry each box sample onto the contact manifold F = 0
  /// (planner/search/manifold_projection.h); 0 = off (the paper: a point uniform in the box).
  int manifold_steps = 0;
  /// Certify a tree edge only when a path to the goal uses it (lazy collision checking): an
  /// edge that fails then cuts its subtree off the tree. The path is still certified edge by
  /// edge before it counts, and re-validated after. Sets ExtendConfig::lazy_edges.
  bool lazy_edges = false;
  /// Lazy edges: a failed edge is first repaired (planner/search/edge_repair.h: split at retracted
  /// midpoints, at most this many times along a branch) and its subtree is cut off only when
  /// that fails; 0 = cut at once.
  int lazy_repair_depth = 3;
  std::size_t max_boxes = 20'000'000;  ///< stop refining beyond this many boxes
  /// Address space (bytes) the search may grow into; 0: no limit. `cmg plan` sets the process's
  /// RLIMIT_AS (the bench's memory cap): the search stops ("memory limit reached") while the
  /// next growth of its tree and boxes and a reserve for the report still fit.
  std::size_t memory_limit = 0;
  double path_resolution = 0.01;  ///< max sample travel between returned configurations
  bool keep_tree = false;         ///< return the explored tree (PlanResult::tree)
  /// "pose": reach the goal pose (a straight certified edge to it, as the paper); "disassembled":
  /// stop at the first node where Assemble-Them-All's test holds
  /// (planner/search/disassembly_test.h).
  std::string goal_test = "pose";
};

struct PlanStats {
  std::uint64_t iterations = 0;
  std::uint64_t nodes = 0;
  std::uint64_t goal_attempts = 0;
  std::uint64_t rotations = 0;
  /// Extensions done when the neighbour index moved to the oracle frame (--neighbor-frame auto);
  /// 0 = it did not.
  std::uint64_t neighbor_switch_iteration = 0;
  std::uint64_t lazy_certified = 0;  ///< lazy edges certified on candidate paths
  std::uint64_t lazy_failures = 0;   ///< lazy edges that failed (their subtrees cut off)
  std::uint64_t lazy_repaired = 0;   ///< failed lazy edges repaired instead (not in failures)
  std::uint64_t repair_nodes = 0;    ///< nodes those repairs inserted
  std::uint64_t dead_nodes = 0;      ///< nodes cut off by those failures
  std::size_t boxes = 0;
  /// Bytes the tree (nodes, parents, edge frames, flags, neighbour index) and the boxes hold.
  std::size_t tree_bytes = 0, box_bytes = 0;
  bool memory_limit_reached = false;  ///< the search stopped at PlannerConfig::memory_limit
  int refine_level = 0;
  double refine_seconds = 0.0;
  std::uint64_t refine_work = 0;  ///< oracle work of all Refine calls (oracle_work units)
  std::uint64_t expand_work = 0;  ///< oracle work of the extensions and goal edges
  double search_seconds = 0.0;
  double best_goal_distance = 0.0;  ///< closest approach of the tree to the goal (d_C)
  /// Progress that changes before the goal is reached (planner/search/exploration_coverage.h):
  /// distinct pose cells the nodes occupy, and how far any node got from the start.
  std::size_t explored_cells = 0;
  double farthest_translation = 0.0;  ///< normalized units
  double farthest_rotation = 0.0;     ///< radians
  ExtendStats extend;
  std::vector<SubdivisionLevelStats> levels;
};

/// The deterministic cost measure of the refine schedule, in sample evaluations: a weighted sum
/// of the oracle's counters.
std::uint64_t oracle_work(std::uint64_t queries, std::uint64_t sphere_tests, std::uint64_t points);

struct PlanResult {
  PlanStatus status = PlanStatus::kUnknown;
  std::string message;
  std::vector<Config> path;  ///< start .. goal, oracle frame, normalized chart, dense: the
                             ///< certified motions sampled every path_resolution of travel
  PlanStats stats;
  /// With PlannerConfig::keep_tree: every tree node (oracle frame, normalized chart) and the
  /// index of its parent (-1 for the start), whether or not the goal was reached.
  std::vector<Config> tree;
  std::vector<int> tree_parent;
};

struct PlanProgress {
  double elapsed = 0.0;
  const PlanStats* stats = nullptr;
};

/// Plans from start to goal (normalized chart, oracle frame). `interrupt` (may be null) stops
/// the search cleanly when set; `progress` (may be empty) is called about once a second.
/// `disassembly` is required with goal_test "disassembled"; the path then ends at the first
/// extension end that passes it instead of at `goal`.
PlanResult plan_rrt(const ClearanceOracle& oracle, const Config& start, const Config& goal,
                    const PlannerConfig& config, const std::atomic<bool>* interrupt = nullptr,
                    const std::function<void(const PlanProgress&)>& progress = {},
                    const DisassemblyTest* disassembly = nullptr);

/// Sets `result` to kInvalidStart / kInvalidGoal with the penetration (normalized) and returns
/// false when start or goal is not in the delta-free space (both directions). Shared by every
/// planner so they refuse the same problems with the same message.
bool check_endpoints(const StateValidity& validity, const Config& start, const Config& goal,
                     PlanResult& result);

/// The default translation half-width: the smallest origin-centred box that holds the assembly
/// (the unit sphere), the start and the goal, widened by one assembly radius, i.e.
/// max(1, |start xyz|_inf, |goal xyz|_inf) + 1. The margin lets samples pull the part clear of
/// the assembly and past the goal; docs/experiments.md, "Sampling box", has the measurements.
double auto_workspace(const Config& start, const Config& goal);

/// The translation bounds of the samples (and of cmg's root box, and OMPL's state space):
/// workspace_box when set, else the cube +-workspace.
ChartBounds translation_bounds(const PlannerConfig& config);

/// Throws InputError for an unknown planner name or impossible parameters.
void validate(const PlannerConfig& config);

}  // namespace cmg
