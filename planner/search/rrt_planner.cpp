#include "planner/search/rrt_planner.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "models/error.h"
#include "models/memory_usage.h"
#include "models/path.h"
#include "models/stop_flag.h"
#include "planner/search/edge_repair.h"
#include "planner/search/exploration_coverage.h"
#include "planner/search/manifold_projection.h"
#include "planner/search/nearest_neighbor.h"
#include "planner/search/sparse_cells.h"

namespace cmg {

std::uint64_t oracle_work(std::uint64_t queries, std::uint64_t sphere_tests, std::uint64_t points) {
  // Weights in sample evaluations, from the search's measured costs (about 14 ns per point with
  // ~4,000 points per contact scan) and the refine's (~1.7 us per early-exit query of a few
  // points): a query's set-up costs ~100 points, a sphere bound ~5. Counting points alone made
  // the refine, which is mostly set-up, take a third of the time under a 1/10 budget.
  return points + 5 * sphere_tests + 100 * queries;
}

double auto_workspace(const Config& start, const Config& goal) {
  return std::max(
             {1.0, start.head<3>().cwiseAbs().maxCoeff(), goal.head<3>().cwiseAbs().maxCoeff()}) +
         1.0;
}

ChartBounds translation_bounds(const PlannerConfig& config) {
  if (config.workspace_box) return *config.workspace_box;
  ChartBounds b;
  b.lo = Eigen::Vector3d::Constant(-config.workspace);
  b.hi = Eigen::Vector3d::Constant(config.workspace);
  return b;
}

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kUnknown:
      return "unknown";
    case PlanStatus::kInvalidStart:
      return "invalid start";
    case PlanStatus::kInvalidGoal:
      return "invalid goal";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kApproximate:
      return "approximate solution";
    case PlanStatus::kExactSolution:
      return "exact solution";
    case PlanStatus::kCrash:
      return "crash";
    case PlanStatus::kAbort:
      return "interrupted";
  }
  return "unknown";
}

void validate(const PlannerConfig& c) {
  if (c.planner != "cmg" && c.planner != "trrrt" && c.planner != "rrt")
    throw InputError("unknown planner \"" + c.planner + "\" (built-in: cmg, trrrt, rrt)");
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw InputError(std::string(name) + " must be a positive number, got " + std::to_string(v));
  };
  positive(c.time_limit, "--time-limit");
  positive(c.extend.eta, "--eta");
  // A step is never longer than the distance to its target, but the section search starts at
  // eta / 2 off the node: with eta 1e20 ring_on_rod's edges reached nodes 5e19 away and the
  // plan crashed; 1e6 did not solve it in 15 s, 1e5 still did. 10 spans the assembly and a turn.
  // Below 1e-6 (the resolutions' floor) an extension of --max-steps steps moves nothing
  // measurable: 1e-20 ran to its time limit unsolved.
  if (c.extend.eta > 10 || c.extend.eta < 1e-6)
    throw InputError(
        "--eta must be in [1e-6, 10] (normalized: the assembly's radius is 1; the "
        "default is 0.01), got " +
        message_number(c.extend.eta));
  positive(c.refine_factor, "--refine-factor");
  positive(c.refine_scale, "--refine-scale");
  positive(c.workspace, "--workspace");
  if (c.workspace_box) {
    // The limit of --workspace (sparse cells and float poses hold within it).
    const ChartBounds& b = *c.workspace_box;
    if (!b.lo.allFinite() || !b.hi.allFinite() || !(b.lo.array() < b.hi.array()).all() ||
        !(b.lo.cwiseAbs().maxCoeff() <= 1e4) || !(b.hi.cwiseAbs().maxCoeff() <= 1e4))
      throw InputError(
          "the workspace box must have lo < hi on each axis within +-10000 normalized units");
  }
  positive(c.path_resolution, "path resolution");
  if (!(c.goal_bias >= 0 && c.uniform_fraction >= 0 && c.goal_bias + c.uniform_fraction <= 1))
    throw InputError("--goal-bias and --uniform-fraction must be >= 0 and sum to <= 1");
  if (!(c.local_fraction >= 0 && c.local_fraction <= 1))
    throw InputError("--local-fraction must be in [0, 1]");
  if (c.lazy_edges && c.local_fraction > 0)
    throw InputError("--lazy-edges and --local-fraction cannot be combined");
  if (c.lazy_repair_depth < 0 || c.lazy_repair_depth > 8)
    throw InputError("--lazy-repair-depth must be in [0, 8]");
  if (c.manifold_steps < 0 || c.manifold_steps > 100)
    throw InputError("--manifold-steps must be in [0, 100]");
  positive(c.local_cell, "--local-cell");
  positive(c.local_radius, "--local-radius");
  if (c.extend.max_steps < 1) throw InputError("--max-steps must be >= 1");
  if (c.extend.step_halvings < 0 || c.extend.step_halvings > 10)
    throw InputError("--step-halvings must be in [0, 10]");
  if (c.extend.section_search < 0 || c.extend.section_search > 100000)
    throw InputError("--section-search must be in [0, 100000]");
  if (c.rotation_interval < 0)
    throw InputError("--rotation-interval must be >= 0 (0 = no rotations), got " +
                     std::to_string(c.rotation_interval));
  if (c.batch < 1 || c.batch > 4096) throw InputError("--batch must be in [1, 4096]");
  if (c.threads < 0) throw InputError("--threads must be >= 0");
  if (c.initial_refines < 0 || c.initial_refines > 60)
    throw InputError("--initial-refines must be in [0, 60]");
  if (!(c.extend.node_margin > 0 && c.extend.node_margin < 1))
    throw InputError("--node-margin must be in (0, 1)");
  if (!(c.extend.deep_margin == 0 ||
        (c.extend.deep_margin >= c.extend.node_margin && c.extend.deep_margin < 1)))
    throw InputError("--deep-margin must be 0 (off) or in [--node-margin, 1)");
  if (!(c.extend.retract_target > -c.extend.node_margin && c.extend.retract_target < 1))
    throw InputError("--retract-target must be in (-node_margin, 1)");
  if (c.neighbor_frame != "auto" && c.neighbor_frame != "current" && c.neighbor_frame != "oracle")
    throw InputError("--neighbor-frame must be auto, current or oracle, got \"" + c.neighbor_frame +
                     "\"");
  if (c.sampler != "subdivision" && c.sampler != "uniform")
    throw InputError("--sampler must be subdivision or uniform, got \"" + c.sampler + "\"");
  if (c.sampler != "subdivision" && c.planner != "cmg")
    throw InputError("--sampler sets cmg's sampler; " + c.planner + " samples uniformly");
  if (c.box_measure != "chart" && c.box_measure != "haar")
    throw InputError("--box-measure must be chart or haar, got \"" + c.box_measure + "\"");
  if (!is_goal_test(c.goal_test))
    throw InputError("--goal-test must be pose or disassembled, got \"" + c.goal_test + "\"");
  // The rescue replaces a failed tangent-cone step: without one it would be silently inert.
  if (c.extend.equality_rescue && c.planner == "rrt")
    throw InputError("--equality-rescue needs a contact-aware planner (cmg or trrrt), not rrt");
  if (c.extend.equality_rescue && !c.extend.tangent_cone)
    throw InputError(
        "--equality-rescue retries failed tangent-cone steps and cannot be combined with "
        "--no-tangent-cone");
}

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// The children of every node of a tree given by its parent array (-1 = root), as offsets into
/// one list (compressed rows).
void children_of(const std::vector<int>& parent, std::vector<int>& offsets,
                 std::vector<int>& children) {
  offsets.assign(parent.size() + 1, 0);
  for (int p : parent)
    if (p >= 0) ++offsets[p + 1];
  for (std::size_t i = 0; i < parent.size(); ++i) offsets[i + 1] += offsets[i];
  children.resize(offsets.back());
  std::vector<int> fill(offsets.begin(), offsets.end() - 1);
  for (std::size_t i = 0; i < parent.size(); ++i)
    if (parent[i] >= 0) children[fill[parent[i]]++] = static_cast<int>(i);
}

/// Node order in which every parent precedes its children: insertion order when it already is
/// one, otherwise breadth-first from the root (node 0).
std::vector<int> parents_first_order(const std::vector<int>& parent) {
  bool in_order = true;
  for (std::size_t i = 0; i < parent.size() && in_order; ++i)
    in_order = parent[i] < static_cast<int>(i);
  if (in_order) {
    std::vector<int> identity(parent.size());
    std::iota(identity.begin(), identity.end(), 0);
    return identity;
  }
  std::vector<int> offsets, children, order{0};
  children_of(parent, offsets, children);
  for (std::size_t i = 0; i < order.size(); ++i)
    for (int c = offsets[order[i]]; c < offsets[order[i] + 1]; ++c) order.push_back(children[c]);
  return order;
}

}  // namespace

bool check_endpoints(const StateValidity& validity, const Config& start, const Config& goal,
                     PlanResult& result) {
  const double delta = validity.delta();
  auto reject = [&](PlanStatus status, const char* what, double clearance) {
    result.status = status;
    result.message = std::string(what) + " is in collision: penetration " +
                     std::to_string(-clearance) + " (normalized) exceeds delta " +
                     std::to_string(delta);
    return false;
  };
  const double start_f = validity.clearance(start);
  if (!(start_f > -delta)) return reject(PlanStatus::kInvalidStart, "start", start_f);
  const double goal_f = validity.clearance(goal);
  if (!(goal_f > -delta)) return reject(PlanStatus::kInvalidGoal, "goal", goal_f);
  return true;
}

PlanResult plan_rrt(const ClearanceOracle& oracle, const Config& start_in, const Config& goal_in,
                    const PlannerConfig& config, const std::atomic<bool>* interrupt,
                    const std::function<void(const PlanProgress&)>& progress,
                    const DisassemblyTest* disassembly) {
  validate(config);
  const bool to_pose = config.goal_test == "pose";
  if (!to_pose && !disassembly)
    throw std::invalid_argument("plan_rrt: goal test \"disassembled\" without a DisassemblyTest");
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  PlanResult result;
  PlanStats& st = result.stats;

  StateValidity sv(oracle);
  if (!check_endpoints(sv, start_in, goal_in, result)) return result;

  const bool use_boxes = config.planner == "cmg" && config.sampler == "subdivision";
  const SubdivisionSampler::Measure box_measure = config.box_measure == "haar"
                                                      ? SubdivisionSampler::Measure::kHaar
                                                      : SubdivisionSampler::Measure::kChart;
  ExtendConfig ec = config.extend;
  if (config.planner == "rrt") ec.contact_aware = false;
  ec.lazy_edges = config.lazy_edges;
  const ContactExtender extender(sv, ec);
  const int threads = config.threads > 0 ? config.threads : omp_get_max_threads();

  const ChartBounds bounds = translation_bounds(config);
  SubdivisionSampler sampler(bounds);
  // Work is counted from the oracle's counters (deterministic, and proportional to time), so the
  // refine schedule T_refine * factor < T_expand does not depend on the machine or threads.
  std::atomic<std::uint64_t> refine_counted{0};
  auto box_clearance = [&oracle, &refine_counted, &config](const Config& q, double half_diagonal) {
    // |F_{M2->M1}(q)| < r (paper: forward direction, oracle frame).
    const double r = config.refine_scale * half_diagonal;
    const OracleCounters before = oracle_counters();
    const Eigen::Isometry3d pose = config_to_isometry(q);
    const bool keep = !oracle.is_above_forward(pose, r) && oracle.is_above_forward(pose, -r);
    const OracleCounters& after = oracle_counters();
    refine_counted.fetch_add(
        oracle_work(after.queries - before.queries, after.sphere_tests - before.sphere_tests,
                    after.points - before.points),
        std::memory_order_relaxed);
    return keep;
  };
  // A refine stops with the search: at Ctrl-C or the time limit (the level is then dropped).
  const std::function<bool()> refine_stop = [&] {
    return stop_requested(interrupt) || elapsed() >= config.time_limit;
  };
  // Whether `growth` more bytes (plus the next doubling of the tree's arrays and a reserve for
  // post-processing and the report: a tenth of the limit, at least 64 MB) would pass the limit.
  auto memory_short = [&](std::size_t growth) {
    if (config.memory_limit == 0) return false;
    const std::size_t reserve = std::max<std::size_t>(config.memory_limit / 10, 64u << 20);
    return address_space_bytes() + st.tree_bytes + growth + reserve > config.memory_limit;
  };
  bool memory_stop = false;
  auto do_refine = [&] {
    // A refine holds the old and the new boxes (up to two children each) at once.
    if (memory_short(2 * st.box_bytes)) {
      memory_stop = true;
      return;
    }
    const auto r0 = clock::now();
    if (sampler.size() * 2 <= config.max_boxes) sampler.refine(box_clearance, threads, refine_stop);
    st.refine_seconds += std::chrono::duration<double>(clock::now() - r0).count();
    st.refine_work = refine_counted.load();
  };
  // The time limit holds here too: 60 initial refines ran 34 s (12.5M boxes) of a 20 s limit.
  if (use_boxes)
    for (int i = 0; i < config.initial_refines && !refine_stop(); ++i) do_refine();

  // The planner works in the current (randomly rotated) frame; start and goal are kept in it.
  Eigen::Matrix3d frame = Eigen::Matrix3d::Identity();
  Config start = start_in, goal = goal_in;
  // A chart line is a different motion in each frame: each node is stored in the frame in which
  // its incoming edge was certified (edge_frame), exactly as the extension produced it, so the
  // path reproduces exactly the certified motions and a rotation moves no node. The neighbour
  // index holds the nodes in the current frame (re-expressed at every rotation, O(nodes)) or,
  // with neighbor_frame "oracle", in the oracle frame (the chart of the boxes and their
  // samples), which a rotation does not touch: on Elk's 2.8M-node trees, rotating every node
  // every 100 extensions and scanning the index again took over half the time.
  std::vector<Config> nodes{start};
  std::vector<int> parent{-1};
  std::vector<Eigen::Matrix3d> frames{frame};
  std::vector<int> edge_frame{0};
  // Node i in the chart of frames[f] (frames[0] is the oracle frame); exact in its own frame.
  auto node_in = [&](int f, int i) -> Config {
    const int e = edge_frame[i];
    if (f == e) return nodes[i];
    return rotate_config(frames[f] * frames[e].transpose(), nodes[i]);
  };
  // "auto" starts in the current frame (both agree until the first rotation) and moves to the
  // oracle frame at the first rotation after the tree reached neighbor_switch nodes.
  bool index_current = config.neighbor_frame != "oracle";
  const bool index_switches = config.neighbor_frame == "auto";
  auto index_point = [&](int i) {  // node i as the neighbour index holds it
    return node_in(index_current ? static_cast<int>(frames.size()) - 1 : 0, i);
  };
  NearestNeighbors nn;
  nn.add(start);
  // Lazy edges: whether each node's incoming edge is certified, and the nodes cut off by a failed
  // one. A dead node stays in `nodes` but the neighbour index sees it at a point no sample is
  // near, so nothing grows from it again.
  std::vector<char> certified{1}, dead{0};
  auto count_storage = [&] {
    st.nodes = nodes.size();
    st.boxes = sampler.size();
    st.refine_level = sampler.level();
    st.tree_bytes = nodes.capacity() * sizeof(Config) + parent.capacity() * sizeof(int) +
                    frames.capacity() * sizeof(Eigen::Matrix3d) +
                    edge_frame.capacity() * sizeof(int) + certified.capacity() + dead.capacity() +
                    nn.memory_bytes();
    st.box_bytes = sampler.memory_bytes();
  };
  auto rebuild_nn = [&] {  // after a rotation or a cut; dead nodes parked (never returned)
    std::vector<Config> points(nodes.size());
#pragma omp parallel for num_threads(threads)
    for (std::size_t i = 0; i < points.size(); ++i)
      if (!dead[i]) points[i] = index_point(static_cast<int>(i));
    nn.rebuild(points, &dead);
  };
  // Marks node k and every node below it dead (a repair may give a node a parent with a
  // higher index, so the subtree is walked, not the index range above k).
  auto cut_subtree = [&](int k) {
    std::vector<int> offsets, children, stack{k};
    children_of(parent, offsets, children);
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      if (!dead[n]) {
        dead[n] = 1;
        ++st.dead_nodes;
      }
      for (int c = offsets[n]; c < offsets[n + 1]; ++c) stack.push_back(children[c]);
    }
    rebuild_nn();
  };
  ExtendWorkspace repair_ws;
  std::vector<Config> repair_chain;
  // Certifies the not yet certified edges from the root to node n, each in the frame it was
  // planned in (the motion the path will reproduce). A failing edge is repaired in that frame
  // (planner/search/edge_repair.h: the inserted nodes take the edge's place); if that fails too,
  // its subtree is cut off and the result is false.
  auto certify_lazy_path = [&](int n) {
    std::vector<int> todo;
    for (int k = n; k > 0 && !certified[k]; k = parent[k]) todo.push_back(k);
    for (auto it = todo.rbegin(); it != todo.rend(); ++it) {
      const int k = *it;
      const Eigen::Matrix3d& fe = frames[edge_frame[k]];
      sv.set_frame(fe);
      const OracleCounters before = oracle_counters();
      const Config a = node_in(edge_frame[k], parent[k]), b = nodes[k];
      bool ok = sv.edge_valid(a, b, &st.extend.edges);
      bool repaired = false;
      if (!ok && config.lazy_repair_depth > 0) {
        repair_chain.clear();
        ExtendStats repair_stats;
        repaired = repair_edge(extender, a, b, config.lazy_repair_depth, repair_chain, repair_ws,
                               repair_stats);
        st.extend.edges.edges += repair_stats.edges.edges;
        st.extend.edges.checks += repair_stats.edges.checks;
      }
      const OracleCounters& after = oracle_counters();
      st.expand_work +=
          oracle_work(after.queries - before.queries, after.sphere_tests - before.sphere_tests,
                      after.points - before.points);
      sv.set_frame(frame);
      ++st.lazy_certified;
      if (repaired) {
        // The inserted nodes, in frame e, certified in it like the edge was.
        for (const Config& q_e : repair_chain) {
          nodes.push_back(q_e);
          parent.push_back(parent[k]);
          edge_frame.push_back(edge_frame[k]);
          certified.push_back(1);
          dead.push_back(0);
          nn.add(index_point(static_cast<int>(nodes.size()) - 1));
          parent[k] = static_cast<int>(nodes.size()) - 1;
        }
        ++st.lazy_repaired;
        st.repair_nodes += repair_chain.size();
        ok = true;
      }
      if (ok) {
        certified[k] = 1;
        continue;
      }
      ++st.lazy_failures;
      cut_subtree(k);
      return false;
    }
    return true;
  };
  SparseCellIndex cells(config.local_cell);
  const bool use_cells = config.local_fraction > 0;
  if (use_cells) cells.add(start.head<3>(), 0);
  st.best_goal_distance = config_distance(start, goal);
  ExplorationCoverage coverage(start_in);

  std::mt19937_64 rotation_rng(splitmix(config.seed ^ 0x5eed0f0e));
  std::vector<ExtendWorkspace> workspaces(config.batch);
  std::vector<std::vector<Config>> chains(config.batch);
  std::vector<int> near_index(config.batch);
  std::vector<int> local_node(config.batch, -1);
  // --manifold-steps: which of the round's samples are box samples still to be carried onto the
  // contact manifold, and those samples in the oracle frame.
  std::vector<char> to_project(config.batch, 0);
  std::vector<Config> unprojected(config.batch);
  std::vector<std::vector<Contact>> projection_scratch(config.batch);
  std::vector<ExtendStats> batch_stats(config.batch);
  std::vector<char> reaches_goal(config.batch);
  std::vector<Config> sample_oracle(config.batch);  // the round's samples, oracle frame
  double last_progress = 0.0;
  int solved_node = -1;
  std::uint64_t next_rotation = config.rotation_interval > 0 ? config.rotation_interval : 0;

  while (true) {
    const double now = elapsed();
    if (interrupt && *interrupt) {
      result.status = PlanStatus::kAbort;
      result.message = "interrupted";
      break;
    }
    if (now >= config.time_limit ||
        (config.max_iterations && st.iterations >= config.max_iterations)) {
      result.status = PlanStatus::kTimeout;
      result.message = now >= config.time_limit ? "time limit reached" : "iteration limit reached";
      break;
    }
    if (use_boxes && static_cast<double>(st.refine_work) * config.refine_factor <
                         static_cast<double>(st.expand_work))
      do_refine();
    if (memory_stop || memory_short(0)) {
      result.status = PlanStatus::kTimeout;
      result.message = "memory limit reached (address space " +
                       std::to_string(address_space_bytes() >> 20) + " MB of the " +
                       std::to_string(config.memory_limit >> 20) + " MB limit)";
      st.memory_limit_reached = true;
      break;
    }
    if (next_rotation && config.planner != "rrt" && st.iterations >= next_rotation) {
      // Re-express everything in a uniformly random frame; the SDF stays as built.
      next_rotation += config.rotation_interval;
      const Eigen::Matrix3d r = random_rotation(rotation_rng);
      frame = r * frame;
      sv.set_frame(frame);
      frames.push_back(frame);
      start = rotate_config(r, start);
      goal = rotate_config(r, goal);
      if (index_current && index_switches && nodes.size() >= config.neighbor_switch) {
        index_current = false;
        st.neighbor_switch_iteration = st.iterations;
        rebuild_nn();  // once, into the oracle frame
      } else if (index_current) {
        rebuild_nn();
      }
      ++st.rotations;
    }

    // One round: samples in order; nearest nodes and extensions in parallel (exact nearest
    // neighbours do not depend on how the queries are scheduled).
    const int current = static_cast<int>(frames.size()) - 1;
    for (int b = 0; b < config.batch; ++b) {
      std::mt19937_64 rng(splitmix(config.seed * 0x100000001b3ULL + st.iterations + b));
      Config s;
      to_project[b] = 0;
      // No draw when off, so the default sample sequence is the paper's.
      local_node[b] = use_cells && uniform01(rng) < config.local_fraction ? cells.pick(rng) : -1;
      if (local_node[b] >= 0) {
        s = perturbed_config(node_in(current, local_node[b]), config.local_radius, rng);
      } else {
        const double u = uniform01(rng);
        if (u < config.goal_bias) {
          s = goal;
          sample_oracle[b] = goal_in;
        } else if (use_boxes && u >= config.goal_bias + config.uniform_fraction) {
          unprojected[b] = sampler.sample(rng, box_measure);
          to_project[b] = config.manifold_steps > 0;
          sample_oracle[b] = unprojected[b];
          s = rotate_config(frame, unprojected[b]);
        } else {
          sample_oracle[b] = random_config(rng, bounds);
          s = rotate_config(frame, sample_oracle[b]);
        }
      }
      chains[b].clear();
      batch_stats[b] = ExtendStats{};
      chains[b].push_back(s);  // the sample travels in slot 0 and is removed below
    }
    nn.prepare(config.batch);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (int b = 0; b < config.batch; ++b) {
      const OracleCounters before = oracle_counters();
      // Projections run here, in parallel: each depends on its own sample only.
      Config target = chains[b][0];
      if (to_project[b]) {
        sample_oracle[b] =
            project_to_manifold(oracle, unprojected[b], config.manifold_steps,
                                0.1 * oracle.config().delta, 0.25, bounds, projection_scratch[b]);
        target = rotate_config(frame, sample_oracle[b]);
      }
      chains[b].clear();
      near_index[b] =
          local_node[b] >= 0 ? local_node[b] : nn.find(index_current ? target : sample_oracle[b]);
      extender.extend(node_in(current, near_index[b]), target, chains[b], workspaces[b],
                      batch_stats[b]);
      reaches_goal[b] = 0;
      if (!chains[b].empty())
        reaches_goal[b] = to_pose ? sv.edge_valid(chains[b].back(), goal, &batch_stats[b].edges)
                                  : disassembly->disassembled(config_to_isometry(
                                        rotate_config(frame.transpose(), chains[b].back())));
      const OracleCounters& after = oracle_counters();
      batch_stats[b].oracle_queries = after.queries - before.queries;
      batch_stats[b].oracle_spheres = after.sphere_tests - before.sphere_tests;
      batch_stats[b].oracle_points = after.points - before.points;
      batch_stats[b].oracle_reused_points = after.reused_points - before.reused_points;
    }
    for (int b = 0; b < config.batch; ++b) {
      st.extend.add(batch_stats[b]);
      st.expand_work += oracle_work(batch_stats[b].oracle_queries, batch_stats[b].oracle_spheres,
                                    batch_stats[b].oracle_points);
      if (!chains[b].empty()) ++st.goal_attempts;
      int p = near_index[b];
      for (const auto& q : chains[b]) {
        nodes.push_back(q);
        parent.push_back(p);
        edge_frame.push_back(static_cast<int>(frames.size()) - 1);
        p = static_cast<int>(nodes.size()) - 1;
        certified.push_back(!config.lazy_edges);
        dead.push_back(dead[parent.back()]);  // grown this round from a node cut off before it
        if (dead.back()) ++st.dead_nodes;
        const Config q_oracle = rotate_config(frame.transpose(), q);
        if (dead.back())
          nn.add_parked();
        else
          nn.add(index_current ? q : q_oracle);
        if (use_cells) cells.add(q_oracle.head<3>(), p);
        st.best_goal_distance = std::min(st.best_goal_distance, config_distance(q, goal));
        coverage.add(q_oracle);
      }
      ++st.iterations;
      if (reaches_goal[b] && solved_node < 0 && !dead[p] &&
          (!config.lazy_edges || certify_lazy_path(p)))
        solved_node = p;
    }
    count_storage();
    st.explored_cells = coverage.cells();
    st.farthest_translation = coverage.farthest_translation();
    st.farthest_rotation = coverage.farthest_rotation();
    if (solved_node >= 0) {
      result.status = PlanStatus::kExactSolution;
      result.message = to_pose ? "goal reached" : "disassembled";
      break;
    }
    if (progress && now - last_progress >= 1.0) {
      last_progress = now;
      st.search_seconds = now - st.refine_seconds;
      progress({now, &st});
    }
  }
  count_storage();
  st.levels = sampler.levels();
  st.search_seconds = elapsed() - st.refine_seconds;

  if (config.keep_tree) {
    // Renumbered so that parents precede children (docs/formats.md) even after repairs.
    const std::vector<int> order = parents_first_order(parent);
    std::vector<int> renumbered(nodes.size(), -1);
    for (std::size_t i = 0; i < order.size(); ++i) renumbered[order[i]] = static_cast<int>(i);
    result.tree.reserve(order.size());
    for (int n : order) {
      result.tree.push_back(node_in(0, n));
      result.tree_parent.push_back(parent[n] < 0 ? -1 : renumbered[parent[n]]);
    }
  }
  if (solved_node >= 0) {
    std::vector<int> chain;
    for (int n = solved_node; n >= 0; n = parent[n]) chain.push_back(n);
    std::reverse(chain.begin(), chain.end());
    // Each edge is densified in the chart of the frame it was certified in (where both ends are
    // the very configurations it was certified between), then expressed in the oracle frame.
    auto emit_edge = [&](const Config& a, const Config& b, const Eigen::Matrix3d& fe) {
      const Eigen::Matrix3d to_oracle = fe.transpose();
      const int steps = interpolation_steps(sv.displacement(a, b), config.path_resolution);
      for (int k = 1; k <= steps; ++k)
        result.path.push_back(rotate_config(to_oracle, interpolate(a, b, double(k) / steps)));
    };
    result.path.push_back(start_in);
    for (std::size_t i = 1; i < chain.size(); ++i) {
      const int e = edge_frame[chain[i]];
      emit_edge(node_in(e, chain[i - 1]), nodes[chain[i]], frames[e]);
    }
    if (to_pose) {  // the goal edge was certified in the current frame
      emit_edge(node_in(static_cast<int>(frames.size()) - 1, chain.back()), goal, frame);
      // Exact endpoints (the rotation round trip is only accurate to rounding).
      result.path.back() = goal_in;
    }
  }
  return result;
}

}  // namespace cmg
