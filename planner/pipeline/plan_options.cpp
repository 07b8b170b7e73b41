// `cmg plan`'s settings: the checks of each value.
#include "planner/pipeline/plan_options.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "models/error.h"
#include "models/omplapp_problem.h"
#include "models/path.h"
#include "planner/search/contact_extender.h"
#ifdef CMG_HAVE_OMPL
#include "planner/search/ompl_baselines.h"
#endif

namespace cmg {

SetupConfig resolve(const SetupOptions& o) {
  SetupConfig c = o.config;
  if (o.no_cache)
    c.cache_dir.clear();
  else
    c.cache_dir = o.cache_dir.empty() ? default_cache_dir() : std::filesystem::path(o.cache_dir);
  validate(c, true);
  return c;
}

void validate(const ExactPathConfig& c) {
  if (c.area_samples < 0 || c.area_samples > 10000000)  // as --samples; 1e9 ran out of memory
    throw InputError("--exact-samples must be in [0, 10000000] (0 = no exact check), got " +
                     std::to_string(c.area_samples));
  if (!(c.check_below >= 0 && c.check_below < 1))
    throw InputError("--exact-below must be in [0, 1), got " + std::to_string(c.check_below));
}

bool uses_ompl(const PlannerConfig& config) {
#ifdef CMG_HAVE_OMPL
  return is_ompl_planner(config.planner);
#else
  (void)config;
  return false;
#endif
}

namespace {

bool contains(std::initializer_list<const char*> names, const std::string& name) {
  for (const char* n : names)
    if (name == n) return true;
  return false;
}

// Options that only some planners read. Given to another one they would change nothing, so
// they are refused rather than silently ignored.
void check_options_apply(const std::vector<std::string>& given, const PlannerConfig& pc,
                         bool ompl) {
  // The subdivision sampler and its schedule: cmg only.
  const auto cmg_only = {"--initial-refines", "--refine-factor",    "--refine-scale",
                         "--box-measure",     "--uniform-fraction", "--manifold-steps"};
  for (const auto& name : given)
    if (name == "--sampler" && pc.planner != "cmg")
      throw InputError("--sampler sets cmg's sampler; " + pc.planner +
                       " samples uniformly and does not read it");
  // The contact-aware extension (retraction, contacts, projection): cmg and trrrt.
  const auto contact_only = {"--node-margin",      "--deep-margin",     "--retract-target",
                             "--retraction",       "--clustering",      "--section-search",
                             "--reverse-contacts", "--no-tangent-cone", "--equality-rescue"};
  // The built-in planners' loop and extension; OMPL reads --time-limit, --seed, --workspace.
  const auto builtin_only = {"--max-iterations",
                             "--batch",
                             "--eta",
                             "--max-steps",
                             "--step-halvings",
                             "--rotation-interval",
                             "--neighbor-frame",
                             "--neighbor-switch",
                             "--goal-bias",
                             "--lazy-edges",
                             "--lazy-repair-depth",
                             "--local-fraction",
                             "--local-cell",
                             "--local-radius"};
  for (const auto& name : given)
    if (name == "--neighbor-switch" && pc.neighbor_frame != "auto")
      throw InputError("--neighbor-switch is read with --neighbor-frame auto only, not with " +
                       pc.neighbor_frame);
  for (const auto& name : given) {
    const bool sampler = contains(cmg_only, name), contact = contains(contact_only, name);
    if (ompl && (sampler || contact || contains(builtin_only, name)))
      throw InputError(name + " is read by the built-in planners (cmg, trrrt, rrt) only, not by " +
                       pc.planner);
    if (sampler && pc.planner != "cmg")
      throw InputError(name + " sets cmg's subdivision sampler; " + pc.planner +
                       " samples uniformly and does not read it");
    if (sampler && pc.sampler != "subdivision")
      throw InputError(name + " sets cmg's subdivision sampler; --sampler " + pc.sampler +
                       " does not read it");
    if (contact && pc.planner == "rrt")
      throw InputError(name +
                       " sets the contact-aware extension of cmg and trrrt; rrt takes straight "
                       "steps and does not read it");
  }
}

}  // namespace

void resolve_strict(PlanOptions& o) {
  if (o.strict && o.no_strict) throw InputError("--strict and --no-strict cannot be combined");
  if (!o.strict && !o.no_strict && is_omplapp_problem_file(o.problem_file)) o.strict = true;
}

PlannerConfig resolve_planner(const PlanOptions& o) {
  PlannerConfig pc = o.planner;
  if (o.workspace != "auto") {
    // The whole string must be a number (std::stod alone accepts "2x").
    std::size_t used = 0;
    try {
      pc.workspace = std::stod(o.workspace, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    // Above 1e4 nothing is gained (goals lie within 1,000 radii); 1e38 still ran, 1e39 (past float
    // range) crashed with SIGSEGV.
    if (used != o.workspace.size() || !(pc.workspace > 0) || !(pc.workspace <= 1e4))
      throw InputError(
          "--workspace must be auto or a number in (0, 10000] (normalized: the "
          "assembled pair has radius 1), got \"" +
          o.workspace + "\"");
  }
  pc.keep_tree = o.tree;
  pc.threads = o.setup.config.sdf.threads;
  // trrrt is TR-RRT as published: its own extension (equality projection, Adam retraction,
  // K-means clustering) unless an option says otherwise. Uniform sampling with our extension
  // is cmg's ablation `--sampler uniform`.
  const bool trrrt = pc.planner == "trrrt";
  auto given = [&o](const char* name) {
    return std::find(o.given.begin(), o.given.end(), name) != o.given.end();
  };
  if (o.no_tangent_cone || trrrt) pc.extend.tangent_cone = false;
  pc.extend.retraction =
      parse_retraction(trrrt && !given("--retraction") ? std::string("adam") : o.retraction);
  pc.extend.clustering = parse_contact_clustering(
      trrrt && !given("--clustering") ? std::string("kmeans") : o.clustering);
  const bool use_ompl = uses_ompl(pc);
  if (!use_ompl) validate(pc);  // first: an unknown planner name is the clearer error
  // Every planner, OMPL's too: at 1e300 s RRTConnect stopped at once ("not solved after 0.00 s").
  if (!(pc.time_limit > 0 && pc.time_limit <= 1e7))
    throw InputError("--time-limit must be in (0, 1e7] seconds, got " +
                     message_number(pc.time_limit));
  check_options_apply(o.given, pc, use_ompl);
  if (use_ompl && pc.goal_test != "pose")
    throw InputError("--goal-test " + pc.goal_test +
                     ": the OMPL baselines plan to the goal pose only (--goal-test pose)");
  // Finer than 1e-6 (delta / 5000) a path would need millions of poses or checks per unit.
  // Coarser than 0.1 (a twentieth of the pair's size) a "re-validation" would check almost nothing:
  // at inf it checked each edge at its ends.
  if (!(o.validation_resolution <= 0.1))
    throw InputError("--validation-resolution must be at most 0.1 (normalized), got " +
                     message_number(o.validation_resolution));
  if (!(o.output_resolution >= 1e-6) || !(o.validation_resolution >= 1e-6))
    throw InputError("--output-resolution and --validation-resolution must be at least 1e-6, got " +
                     message_number(o.output_resolution) + " and " +
                     message_number(o.validation_resolution));
  validate(o.exact);
  if (!(o.repair.target >= 0 && o.repair.target <= 1))
    throw InputError("--exact-repair must be 0 (off) or in (0, 1], got " +
                     std::to_string(o.repair.target));
  if (!(o.repair.max_move >= 0) || !std::isfinite(o.repair.max_move))
    throw InputError("--repair-max-move must be >= 0 (0 = no limit), got " +
                     std::to_string(o.repair.max_move));
  if (!(o.repair.edge_limit > 0 && o.repair.edge_limit <= 1))
    throw InputError("--repair-edge-limit must be in (0, 1], got " +
                     std::to_string(o.repair.edge_limit));
  if (o.shortcut_attempts < 0)
    throw InputError("--shortcut-attempts must be >= 0 (0 = no shortcutting), got " +
                     std::to_string(o.shortcut_attempts));
  if (!(o.exact_accept > 0 && o.exact_accept <= 1))
    throw InputError("--exact-accept must be in (0, 1], got " + std::to_string(o.exact_accept));
  if (o.exact_retries < 0)
    throw InputError("--exact-retries must be >= 0, got " + std::to_string(o.exact_retries));
  if (o.margin != "auto") strict_margin(o, 0.0, 0.0);  // a bad number fails before any work
  if (!o.strict)
    for (const char* name : {"--margin", "--certify-resolution"})
      if (std::find(o.given.begin(), o.given.end(), name) != o.given.end())
        throw InputError(std::string(name) + " applies to strict mode only: add --strict");
  if (!(o.certify.resolution >= 1e-6 && o.certify.resolution <= 0.1))
    throw InputError("--certify-resolution must be in [1e-6, 0.1] (normalized), got " +
                     message_number(o.certify.resolution));
  return pc;
}

double strict_margin(const PlanOptions& o, double static_spacing, double moving_spacing) {
  if (o.margin == "auto") return kAutoMarginCells * std::max(static_spacing, moving_spacing);
  double m = 0.0;
  std::size_t used = 0;
  try {
    m = std::stod(o.margin, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != o.margin.size() || !(m > 0 && m < 0.5))
    throw InputError("--margin must be \"auto\" or a clearance in (0, 0.5) (normalized), got \"" +
                     o.margin + "\"");
  return m;
}

}  // namespace cmg
