// `cmg plan`'s option table (the checks of each value: planner/pipeline/plan_options.cpp).
#include "app/plan_options.h"

#include <string>

#include "models/error.h"

namespace cmg::app {

void add_plan_options(CLI::App& app, PlanOptions& o) {
  app.add_option("problem", o.problem_file,
                 "instance.json, scene file or OMPL.app problem file (.cfg)")
      ->required()
      ->check(CLI::ExistingFile);
  auto& c = o.planner;
  app.add_option("--planner", c.planner,
                 "cmg | trrrt (TR-RRT as published: uniform sampling, equality projection, Adam "
                 "retraction, K-means clustering) | rrt | RRTConnect | BKPIECE1 | PRMstar | "
                 "BITstar (OMPL)")
      ->capture_default_str();
  app.add_option("--time-limit", c.time_limit, "seconds of search (at most 1e7)")
      ->capture_default_str();
  app.add_option("--max-iterations", c.max_iterations,
                 "extensions (checked after each round of --batch; 0 = no limit)")
      ->check(kNonNegativeInteger)
      ->capture_default_str();
  app.add_option("--seed", c.seed, "planner seed")
      ->check(kNonNegativeInteger)
      ->capture_default_str();
  app.add_option("--out", o.out_dir, "output folder (default out/<name>-<planner>-s<seed>)");
  app.add_flag("--quiet", o.quiet, "no progress line");
  app.add_flag("--verify", o.verify,
               "replay the path in MuJoCo with the FCL cross-check (writes <name>.replay.json)");
  app.add_flag("--render", o.render, "render a frame strip of the path (<name>.strip.png)");
  app.add_flag("--tree", o.tree,
               "write the explored tree, solved or not (<name>.tree: parent + pose per node, and "
               "its picture <name>.tree.png; cmg, "
               "trrrt, rrt)");
  app.add_option("--batch", c.batch,
                 "extensions per parallel round (results depend on it, not on threads)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--eta", c.extend.eta,
                 "step length (chart metric, normalized units/radians), in [1e-6, 10]")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--max-steps", c.extend.max_steps, "steps per extension")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--node-margin", c.extend.node_margin,
                 "contact steps accept a node only at F > -node_margin * delta (edges between "
                 "nodes are certified at -delta); in (0, 1)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--deep-margin", c.extend.deep_margin,
                 "accept a retraction that cannot reach the node margin when F > -deep_margin * "
                 "delta (tunnels tighter than the margin); 0 = off, else in [node margin, 1)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option(
         "--retraction", o.retraction,
         "gauss-newton: least squares on the penetrating samples | projection: least-norm "
         "correction meeting every contact's linearized constraint (holds tighter tunnels) | "
         "adam: TR-RRT's 50 Adam steps on the squared contact distances | gauss-newton-adam: "
         "gauss-newton, then adam from the stepped pose when it fails")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--retract-target", c.extend.retract_target,
                 "gauss-newton aims the penetrating samples at this x delta (> 0: off the "
                 "surface, 0: on it); in (-node_margin, 1)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--step-halvings", c.extend.step_halvings,
                 "retry a step whose retraction or edge fails at half the length, up to this many "
                 "times")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--reverse-contacts", c.extend.reverse_contacts,
                 "the extension also projects and retracts on the static part's samples inside "
                 "the moving part (reverse direction), not only the moving part's (true/false)")
      ->check(kBooleanWord)
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--section-search", c.extend.section_search,
                 "when a retraction fails, a compass search of at most this many oracle queries "
                 "over the cross-section orthogonal to the step (very narrow tunnels); 0 = off")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--clustering", o.clustering,
                 "contact rows -> constraints: greedy (deepest first, by direction) | kmeans "
                 "(TR-RRT: K-means, k in {2, 3} by silhouette, centres as constraints)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--equality-rescue", c.extend.equality_rescue,
                 "a tangent-cone step that fails is tried once more along TR-RRT's equality "
                 "projection (every contact kept) (true/false)")
      ->check(kBooleanWord)
      ->capture_default_str()
      ->group("Planner");
  app.add_flag("--no-tangent-cone", o.no_tangent_cone,
               "project onto all contact constraints (TR-RRT) instead of the tangent cone")
      ->group("Planner");
  app.add_option("--sampler", c.sampler,
                 "cmg: subdivision (the paper's boxes) | uniform (the ablation: uniform samples, "
                 "the same extension)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--initial-refines", c.initial_refines, "Refine calls before the search (cmg)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--refine-factor", c.refine_factor,
                 "refine when refine work * factor < expansion work (cmg)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--rotation-interval", c.rotation_interval,
                 "extensions between random frame rotations (0 = off)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--neighbor-frame", c.neighbor_frame,
                 "chart of the nearest-node search: current (the rotated frame the extension "
                 "steps in) | oracle (the boxes' frame: rotations cost nothing, for trees of "
                 "millions of nodes) | auto (current, then oracle once the tree holds "
                 "--neighbor-switch nodes)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--neighbor-switch", c.neighbor_switch,
                 "--neighbor-frame auto: tree nodes at which the index moves to the oracle frame")
      ->capture_default_str()
      ->group("Planner");
  app.add_option(
         "--workspace", o.workspace,
         "translation sampling half-width (normalized, at most 10000); auto = max(1, largest "
         "|x|, |y|, |z| "
         "of start and goal) + 1: the assembly, start and goal with one radius to "
         "spare")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--box-measure", c.box_measure,
                 "cmg: chart (paper: uniform in a box's chart coordinates) | haar (boxes and "
                 "points uniform under translation x Haar rotation)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--goal-test", c.goal_test,
                 "pose: reach the goal pose | disassembled: stop once the convex hulls are "
                 "apart and neither bounding box holds the other (Assemble-Them-All)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--goal-bias", c.goal_bias, "probability that a sample is the goal")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--refine-scale", c.refine_scale,
                 "cmg: keep a box iff |F(centre)| < scale * D/2 (1 = the paper; < 1 prunes "
                 "harder, concentrating samples near contact)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--uniform-fraction", c.uniform_fraction,
                 "cmg: probability of a uniform sample instead of a box sample")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--lazy-edges", c.lazy_edges,
                 "certify a tree edge only when a path to the goal uses it (a failing edge is "
                 "repaired, see --lazy-repair-depth, or else its subtree is cut off); the path is "
                 "certified edge by edge before it counts (true/false)")
      ->check(kBooleanWord)
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--lazy-repair-depth", c.lazy_repair_depth,
                 "lazy edges: split a failed edge at retracted midpoints at most this many "
                 "times before its subtree is cut off (0 = cut at once)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--manifold-steps", c.manifold_steps,
                 "cmg: Newton steps carrying each box sample onto the contact manifold F = 0 "
                 "(0 = off: the paper's point uniform in its box)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--local-fraction", c.local_fraction,
                 "probability that an extension starts from a node of a thinly filled "
                 "translation cell (uniform over occupied cells) toward a target near it, "
                 "instead of from a sample's nearest node (narrow tunnels); 0 = off (the paper)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--local-cell", c.local_cell, "--local-fraction: cell edge (normalized units)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--local-radius", c.local_radius,
                 "--local-fraction: standard deviation of the target around the node (chart "
                 "units: normalized, radians)")
      ->capture_default_str()
      ->group("Planner");
  app.add_option("--shortcut-attempts", o.shortcut_attempts, "random shortcut attempts")
      ->capture_default_str()
      ->group("Output");
  app.add_option("--output-resolution", o.output_resolution,
                 "max sample displacement between written poses (normalized, >= 1e-6)")
      ->capture_default_str()
      ->group("Output");
  app.add_option(
         "--validation-resolution", o.validation_resolution,
         "max sample displacement between re-validation checks (normalized, in [1e-6, 0.1])")
      ->capture_default_str()
      ->group("Output");
  add_exact_check_options(app, o.exact);
  app.add_option("--exact-repair", o.repair.target,
                 "after shortcutting, move the path poses whose exact depth is below -this x "
                 "delta (least-norm corrections on the exact contacts; a moved pose is kept only "
                 "if its edges still certify); 0 = off, else in (0, 1]; uses --exact-samples and "
                 "--exact-below (--exact-samples 0: off)")
      ->capture_default_str()
      ->group("Exact check");
  app.add_option("--repair-max-move", o.repair.max_move,
                 "exact repair: a pose moves at most this far from where it was (displacement "
                 "bound, x delta); 0 = no limit (edges longer than --output-resolution are split)")
      ->capture_default_str()
      ->group("Exact check");
  app.add_option("--repair-edge-limit", o.repair.edge_limit,
                 "exact repair: the edges with a deep end are bisected until the exact depth's "
                 "Lipschitz bound keeps them above -this x delta; deeper interpolants become "
                 "poses and are repaired; in (0, 1]")
      ->capture_default_str()
      ->group("Exact check");
  app.add_option(
         "--exact-accept", o.exact_accept,
         "the exact check puts a path within delta when its deepest point (poses and the "
         "repair's interpolants) is shallower than this x delta: below 1, a margin for its "
         "sampling (another sample set, such as replay's, reads a little deeper); in (0, 1]")
      ->capture_default_str()
      ->group("Exact check");
  app.add_option("--exact-retries", o.exact_retries,
                 "when the exact check puts the path beyond delta, search again with derived "
                 "seeds up to this many times in the time left, and keep the first path within "
                 "delta (else the shallowest, which is then not solved); with --strict: when the "
                 "FCL certificate finds a contact (margin x1.5 per search, the first certified "
                 "path kept); 0 = off")
      ->capture_default_str()
      ->group("Exact check");
  app.add_flag("--strict", o.strict,
               "strict mode: no contact at all. Valid means grid clearance > --margin (delta is "
               "the contact band around that offset surface), and a path is solved only when FCL "
               "certifies it collision-free at every pose and along every motion (the exact "
               "repair and exact check are off)")
      ->group("Strict mode");
  app.add_flag("--no-strict", o.no_strict,
               "delta's penetration allowance (the CMG-RRT paper's rule) for an OMPL.app .cfg "
               "problem, which is planned strictly by default (OMPL.app's criterion)")
      ->group("Strict mode");
  app.add_option("--margin", o.margin,
                 "strict mode: clearance the planner keeps (normalized), \"auto\" = " +
                     message_number(kAutoMarginCells) +
                     " x the grid spacing; raised x1.5 on each --exact-retries search after a "
                     "failed certificate")
      ->capture_default_str()
      ->group("Strict mode");
  app.add_option("--certify-resolution", o.certify.resolution,
                 "strict mode: the certificate's discrete step where distances are too small for "
                 "its continuous bound: max travel of any point between FCL checks (normalized)")
      ->capture_default_str()
      ->group("Strict mode");
  add_setup_options(app, o.setup);
}

const std::vector<std::string>& plan_everyday_options() {
  static const std::vector<std::string> names = {"--planner", "--time-limit", "--seed",
                                                 "--threads", "--out",        "--verify",
                                                 "--render",  "--strict"};
  return names;
}

}  // namespace cmg::app
