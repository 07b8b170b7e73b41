#pragma once
// Extension of a tree node toward a sample. Straight steps in free space; in contact (TR-RRT's
// idea) the step direction is projected onto the tangent cone of the clustered contact
// constraints, and each step is retracted into the delta-free space by Gauss-Newton on the
// penetrating samples. Every accepted step is a certified edge.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "planner/search/contact_clustering.h"
#include "planner/search/state_validity.h"

namespace cmg {

struct ExtendConfig {
  double eta = 0.01;          ///< step length in the chart metric (normalized units / radians)
  int max_steps = 50;         ///< steps per extension
  bool contact_aware = true;  ///< false: plain straight steps (rrt)
  bool tangent_cone = true;   ///< constrain only contacts the step would push in (false: TR-RRT's
                              ///< equality projection onto all contact clusters)
  /// With the tangent cone: a step that fails (retraction or edge) is tried once more along
  /// TR-RRT's equality projection, which keeps every contact instead of leaving some.
  bool equality_rescue = false;
  /// How contact rows become constraints (planner/search/contact_clustering.h): greedy (ours) or
  /// TR-RRT's K-means with silhouette-chosen k.
  ContactClustering clustering = ContactClustering::kGreedy;
  int max_clusters = 4;         ///< greedy: at most this many clusters
  double cluster_cosine = 0.9;  ///< greedy: rows within this cosine share a cluster
  /// Accepted nodes satisfy F > -node_margin * delta. 0.98 lets nodes sit in tunnels whose best
  /// clearance is below -delta / 2 (08862), at the cost of deeper paths; together with reverse
  /// contacts and the section search it solves 08862 (commit 85bd7e1, docs/experiments.md).
  double node_margin = 0.98;
  /// When the retraction cannot reach -node_margin * delta, its last iterate is still accepted
  /// if F > -deep_margin * delta (tunnels narrower than the margin, e.g. 08862's elbows);
  /// 0 = off (only node_margin counts). Must be 0 or in [node_margin, 1).
  double deep_margin = 0.0;
  int retract_iterations = 6;
  /// Gauss-Newton aims the penetrating samples at retract_target * delta: > 0 lifts the part
  /// off the surface, 0 puts it on the surface (as TR-RRT's Adam does). In (-node_margin, 1).
  double retract_target = 0.25;
  /// How a step is pulled back into F > -node_margin * delta:
  ///   kGaussNewton - damped least squares on the penetrating samples, aiming at
  ///                  retract_target * delta;
  ///   kProjection  - the least-norm correction meeting every contact's linearized constraint
  ///                  d + J dq >= target just inside the margin (a small QP solved by Hildreth's
  ///                  dual ascent): it maximizes the worst sample, not the sum, so it can hold a
  ///                  tunnel narrower than the least-squares compromise;
  ///   kAdam        - TR-RRT's: 50 Adam steps on the sum of squared contact distances (baseline);
  ///   kGaussNewtonAdam - Gauss-Newton, and when it fails, Adam from the stepped pose.
  enum class Retraction { kGaussNewton, kProjection, kAdam, kGaussNewtonAdam };
  /// Gauss-Newton first; Adam only where least squares is outvoted (commit 15413d7).
  Retraction retraction = Retraction::kGaussNewtonAdam;
  /// A step whose retraction or edge fails is retried at half the length up to this many times
  /// (curved tunnels: the linearization error of a step grows with its square).
  int step_halvings = 0;
  /// When the retraction fails, a compass search of at most this many oracle queries maximizes
  /// F over the 5-D cross-section orthogonal to the step (so it cannot undo the step); the node
  /// is accepted if it reaches the node margin. For tunnels narrower than the error of the
  /// linearized contacts (08862). 0 = off.
  int section_search = 300;
  /// Also the reverse direction's samples (static samples in the moving part's grid) as
  /// contacts: the tangent cone and the retraction then see where the static
  /// part's creases press into the moving part, which the forward rows alone miss (they are
  /// checked, not pulled on).
  bool reverse_contacts = true;
  /// Do not certify the chain's edges here: the planner certifies a tree edge only once a path
  /// to the goal uses it (lazy edges, PlannerConfig::lazy_edges). Nodes are still checked.
  bool lazy_edges = false;
  double min_progress = 0.05;  ///< stop when the projected direction shrinks below this
};

/// The least-norm dq with d_i + row_i . dq >= target for every contact (a QP in 6 unknowns,
/// Hildreth's dual ascent). Sets `feasible` when it converged; otherwise the result is capped at
/// 4x the deepest violation. Used by the projection retraction and the exact repair; `sweeps`
/// bounds the dual ascent (the repair's few hundred near-parallel rows need far more than the
/// retraction's default: with 40, a correction lifts such a pose by ~0.003 delta).
Config least_norm_correction(const std::vector<Contact>& contacts, double target, bool& feasible,
                             int sweeps = 40);

const char* to_string(ExtendConfig::Retraction r);
/// "gauss-newton" | "projection" | "adam" | "gauss-newton-adam"; anything else is an InputError
/// naming the value.
ExtendConfig::Retraction parse_retraction(const std::string& name);

struct ExtendStats {
  std::uint64_t extensions = 0;
  std::uint64_t steps = 0;
  std::uint64_t contact_steps = 0;
  std::uint64_t retractions = 0;
  std::uint64_t retraction_failures = 0;
  std::uint64_t deep_nodes = 0;        ///< retractions accepted at the deep margin only
  std::uint64_t section_searches = 0;  ///< failed retractions handed to the section search
  std::uint64_t section_rescues = 0;   ///< ... that it brought to the node margin
  std::uint64_t adam_rescues = 0;      ///< gauss-newton-adam: Gauss-Newton failures Adam retracted
  std::uint64_t equality_rescues = 0;  ///< failed tangent-cone steps the equality step replaced
  std::uint64_t edge_failures = 0;
  std::uint64_t eager_edges = 0;  ///< lazy: steps certified at once (moved > max(1, 2 eta))
  EdgeCheckStats edges;
  std::uint64_t oracle_queries = 0;        ///< threshold/min queries (each direction counts once)
  std::uint64_t oracle_spheres = 0;        ///< bounding-sphere tests inside those queries
  std::uint64_t oracle_points = 0;         ///< sample evaluations inside those queries
  std::uint64_t oracle_reused_points = 0;  ///< of which read back from the previous motion's end
  void add(const ExtendStats& o);
};

/// Per-thread scratch, reused across extensions (no allocation in steady state).
struct ExtendWorkspace {
  std::vector<Contact> contacts;  ///< during extend: the samples below delta at the current q
  std::vector<ConstraintRow> clusters;
};

class ContactExtender {
 public:
  ContactExtender(const StateValidity& validity, const ExtendConfig& config)
      : validity_(validity), config_(config) {}

  /// Appends to `chain` the configurations reached from `from` toward `target` (each edge
  /// certified valid; `from` itself is not appended).
  void extend(const Config& from, const Config& target, std::vector<Config>& chain,
              ExtendWorkspace& ws, ExtendStats& stats) const;

  /// Pulls q back into F > -node_margin * delta. Returns false when it cannot. Either way
  /// ws.contacts ends as the samples below delta at the final q, which the next step projects
  /// against: one oracle scan serves the acceptance test, the retraction and the next contacts.
  /// `direction` (unit, chart) is the step that led to q; the section search moves only
  /// orthogonally to it (no search without it).
  bool retract(Config& q, ExtendWorkspace& ws, ExtendStats& stats,
               const Config* direction = nullptr) const;

  const ExtendConfig& config() const { return config_; }
  const StateValidity& validity() const { return validity_; }

 private:
  /// Projects `direction` (unit) onto the tangent cone (or space) of the contacts in
  /// ws.contacts; returns the projected direction (not normalized; zero when blocked).
  Config project(const Config& direction, ExtendWorkspace& ws, bool tangent_cone) const;
  /// One step of `len` from q along d / norm (retracted and certified), with the step
  /// halvings; false when every attempt fails. `len` ends as the accepted attempt's length.
  bool take_step(const Config& q, const Config& d, double norm, double& len, Config& next,
                 ExtendWorkspace& ws, ExtendStats& stats) const;
  /// The compass search of ExtendConfig::section_search from q; true when F > accept.
  bool section_search(Config& q, const Config& direction, double accept, ExtendStats& stats) const;

  const StateValidity& validity_;
  ExtendConfig config_;
};

}  // namespace cmg
