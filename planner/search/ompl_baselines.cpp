#include "planner/search/ompl_baselines.h"

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "models/error.h"
#include "planner/search/state_validity.h"

namespace cmg {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr double kPieceRotation = 0.02;     ///< rad: output pieces and lastValid pieces
constexpr double kPieceTranslation = 0.01;  ///< lastValid pieces (normalized units)
constexpr int kMaxPieces = 1024;
constexpr int kProbeStates = 31;  ///< plain validity checks before certifying a motion

Eigen::Isometry3d state_to_isometry(const ob::State* state) {
  const auto* s = state->as<ob::SE3StateSpace::StateType>();
  const auto& r = s->rotation();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(s->getX(), s->getY(), s->getZ());
  return t;
}

Config state_to_config(const ob::State* state) {
  return isometry_to_config(state_to_isometry(state));
}

void config_to_state(const Config& q, ob::State* state) {
  auto* s = state->as<ob::SE3StateSpace::StateType>();
  const Eigen::Isometry3d t = config_to_isometry(q);
  const Eigen::Quaterniond r(t.linear());
  s->setXYZ(q[0], q[1], q[2]);
  s->rotation().x = r.x();
  s->rotation().y = r.y();
  s->rotation().z = r.z();
  s->rotation().w = r.w();
}

/// Translation distance and rotation angle (not OMPL's half-angle SO3 distance) of a motion.
struct MotionSize {
  double translation = 0.0;
  double rotation = 0.0;
};

MotionSize motion_size(const ob::State* a, const ob::State* b) {
  const auto* sa = a->as<ob::SE3StateSpace::StateType>();
  const auto* sb = b->as<ob::SE3StateSpace::StateType>();
  const auto &ra = sa->rotation(), &rb = sb->rotation();
  const double dot = std::abs(ra.x * rb.x + ra.y * rb.y + ra.z * rb.z + ra.w * rb.w);
  const double na = std::sqrt(ra.x * ra.x + ra.y * ra.y + ra.z * ra.z + ra.w * ra.w);
  const double nb = std::sqrt(rb.x * rb.x + rb.y * rb.y + rb.z * rb.z + rb.w * rb.w);
  MotionSize m;
  m.translation =
      std::hypot(sb->getX() - sa->getX(), sb->getY() - sa->getY(), sb->getZ() - sa->getZ());
  m.rotation = 2.0 * std::acos(std::min(1.0, dot / (na * nb)));
  return m;
}

class ChartValidityChecker final : public ob::StateValidityChecker {
 public:
  ChartValidityChecker(const ob::SpaceInformationPtr& si, const StateValidity& validity)
      : ob::StateValidityChecker(si), validity_(validity) {}
  bool isValid(const ob::State* state) const override {
    return validity_.valid(state_to_config(state));
  }

 private:
  const StateValidity& validity_;
};

/// Certifies OMPL's own interpolation (translation lerp, rotation slerp: constant speed, so any
/// moving-frame point p travels at most |dt| + |p| * angle, pro rata over any sub-interval) with
/// ClearanceOracle::certify_motion, the same displacement-bound certificate as our chart edges.
/// Thread-safe (PRM checks from two threads); the valid/invalid counters are approximate then.
class CertifiedMotionValidator final : public ob::MotionValidator {
 public:
  CertifiedMotionValidator(const ob::SpaceInformationPtr& si, const ClearanceOracle& oracle,
                           double resolution)
      : ob::MotionValidator(si), oracle_(oracle), resolution_(resolution) {}

  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    const MotionSize m = motion_size(s1, s2);
    const bool ok = probe_invalid(s1, s2, m) < 0 && certify(s1, s2, m, 0.0, 1.0);
    ++(ok ? valid_ : invalid_);
    return ok;
  }

  /// On failure, lastValid gets the end of the longest certified prefix made of pieces of at
  /// most kPieceRotation / kPieceTranslation (t = 0 when the first piece fails).
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& lastValid) const override {
    const MotionSize m = motion_size(s1, s2);
    const double bad = probe_invalid(s1, s2, m);
    if (bad < 0 && certify(s1, s2, m, 0.0, 1.0)) {
      ++valid_;
      return true;
    }
    const double end = bad < 0 ? 1.0 : bad;  // the prefix ends before a known invalid state
    const double want =
        end * std::max(m.rotation / kPieceRotation, m.translation / kPieceTranslation);
    const int n = std::clamp(static_cast<int>(std::ceil(want)), 1, kMaxPieces);
    double t = 0.0;
    int k = 1;
    for (; k <= n; ++k) {
      const double next = end * k / n;
      if (!certify(s1, s2, m, t, next)) break;
      t = next;
    }
    if (k > n) {  // every piece certified (then bad < 0): the whole motion is valid after all
      ++valid_;
      return true;
    }
    ++invalid_;
    lastValid.second = t;
    if (lastValid.first) si_->getStateSpace()->interpolate(s1, s2, t, lastValid.first);
    return false;
  }

 private:
  /// Cheap early rejection: plain validity of up to kProbeStates interior states in van der
  /// Corput order (1/2, 1/4, 3/4, 1/8, ...), about one per 2.5 pieces. Returns the t
  /// of an invalid one, or -1. Never rejects a motion certify() would accept.
  double probe_invalid(const ob::State* s1, const ob::State* s2, const MotionSize& m) const {
    const double want =
        std::max(m.rotation / kPieceRotation, m.translation / kPieceTranslation) / 2.5;
    const int count = std::min(kProbeStates, static_cast<int>(std::ceil(want)) - 1);
    if (count <= 0) return -1.0;
    const ob::StateSpace& space = *si_->getStateSpace();
    ob::State* probe = space.allocState();
    double bad = -1.0;
    for (unsigned i = 1; i <= static_cast<unsigned>(count) && bad < 0; ++i) {
      double t = 0.0, f = 0.5;  // radical inverse of i in base 2
      for (unsigned j = i; j; j >>= 1, f *= 0.5)
        if (j & 1u) t += f;
      space.interpolate(s1, s2, t, probe);
      if (!si_->isValid(probe)) bad = t;
    }
    space.freeState(probe);
    return bad;
  }

  bool certify(const ob::State* s1, const ob::State* s2, const MotionSize& m, double t0,
               double t1) const {
    const ob::StateSpace& space = *si_->getStateSpace();
    ob::State* scratch = space.allocState();
    auto pose_at = [&](double u) {
      space.interpolate(s1, s2, t0 + u * (t1 - t0), scratch);
      return state_to_isometry(scratch);
    };
    const double slack = 1.0 + 1e-9;  // rounding of the interpolation
    const double span = (t1 - t0) * slack;
    const bool ok =
        oracle_.certify_motion(pose_at, span * m.translation, span * m.rotation, resolution_);
    space.freeState(scratch);
    return ok;
  }

  const ClearanceOracle& oracle_;
  double resolution_;
};

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si) {
  if (name == "RRTConnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "BKPIECE1") return std::make_shared<og::BKPIECE1>(si);
  if (name == "PRMstar") return std::make_shared<og::PRMstar>(si);
  auto bit = std::make_shared<og::BITstar>(si);
  bit->setUseKNearest(false);  // r-disc; the k-nearest variant renames itself kBITstar
  // The r-disc radius assumes Euclidean balls; balls of OMPL's SE(3) metric (translation +
  // half rotation angle) hold ~6x less volume, and with the default factor 1.1 the goal often
  // stayed unconnected on an easy problem. 2.0 makes up for that with a margin.
  bit->setRewireFactor(2.0);
  bit->setSamplesPerBatch(500);  // default 100; denser batches for narrow passages
  bit->setStopOnSolnImprovement(true);
  return bit;
}

/// Sets OMPL's (global) log level for the scope and restores it afterwards.
class LogLevelScope {
 public:
  explicit LogLevelScope(ompl::msg::LogLevel level) : saved_(ompl::msg::getLogLevel()) {
    ompl::msg::setLogLevel(level);
  }
  ~LogLevelScope() { ompl::msg::setLogLevel(saved_); }
  LogLevelScope(const LogLevelScope&) = delete;
  LogLevelScope& operator=(const LogLevelScope&) = delete;

 private:
  ompl::msg::LogLevel saved_;
};

/// OMPL seeds are 32-bit and nonzero.
std::uint_fast32_t ompl_seed(std::uint64_t seed) {
  const auto s = static_cast<std::uint32_t>(seed ^ (seed >> 32));
  return s == 0 ? 0x9e3779b9u : s;
}

/// Appends the motion a -> b (without a) sampled at t = k / n, n the smallest power-of-two
/// multiple of the first estimate for which consecutive chart configurations are at most 0.02 rad
/// and `resolution` of sample travel apart (chart angles are not linear along a slerp).
void append_motion(const ob::StateSpace& space, const StateValidity& validity, const ob::State* a,
                   const ob::State* b, double resolution, std::vector<Config>& out) {
  const Config qa = state_to_config(a);
  const double want = std::max(motion_size(a, b).rotation / kPieceRotation,
                               validity.displacement(qa, state_to_config(b)) / resolution);
  int n = std::max(1, static_cast<int>(std::ceil(want)));
  ob::State* piece = space.allocState();
  std::vector<Config> pieces;
  for (bool dense = false; !dense; n *= 2) {
    pieces.clear();
    dense = true;
    Config prev = qa;
    for (int k = 1; k <= n; ++k) {
      space.interpolate(a, b, static_cast<double>(k) / n, piece);
      pieces.push_back(state_to_config(piece));
      dense = dense && (validity.displacement(prev, pieces.back()) <= resolution || n >= 1 << 16);
      prev = pieces.back();
    }
  }
  space.freeState(piece);
  out.insert(out.end(), pieces.begin(), pieces.end());
}

}  // namespace

std::vector<std::string> ompl_planner_names() {
  return {"RRTConnect", "BKPIECE1", "PRMstar", "BITstar"};
}

bool is_ompl_planner(const std::string& name) {
  const auto names = ompl_planner_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

PlanResult plan_ompl(const ClearanceOracle& oracle, const Config& start, const Config& goal,
                     const PlannerConfig& config, const std::atomic<bool>* interrupt) {
  if (!is_ompl_planner(config.planner))
    throw InputError("unknown OMPL planner \"" + config.planner +
                     "\" (RRTConnect, BKPIECE1, PRMstar, BITstar)");
  if (!(config.time_limit > 0) || !(config.workspace > 0) || !(config.path_resolution > 0))
    throw InputError("time limit, workspace and path resolution must be positive");
  using clock = std::chrono::steady_clock;
  PlanResult result;
  PlanStats& st = result.stats;

  StateValidity validity(oracle);
  if (!check_endpoints(validity, start, goal, result)) return result;

  LogLevelScope quiet(ompl::msg::LOG_WARN);
  {
    // Global: RNGs created from here on draw their seeds from it. Re-seeding in one process
    // works but makes OMPL log an error, which is muted.
    LogLevelScope mute(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(ompl_seed(config.seed));
  }

  try {
    auto space = std::make_shared<ob::SE3StateSpace>();
    ob::RealVectorBounds bounds(3);
    const ChartBounds box = translation_bounds(config);
    for (int i = 0; i < 3; ++i) {
      const double margin = 0.05 * (box.hi[i] - box.lo[i]) / 2;  // start and goal strictly inside
      bounds.setLow(i, std::min(box.lo[i], std::min(start[i], goal[i]) - margin));
      bounds.setHigh(i, std::max(box.hi[i], std::max(start[i], goal[i]) + margin));
    }
    space->setBounds(bounds);
    auto si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<ChartValidityChecker>(si, validity));
    si->setMotionValidator(
        std::make_shared<CertifiedMotionValidator>(si, oracle, validity.resolution));
    si->setup();

    ob::ScopedState<> s(space), g(space);
    config_to_state(start, s.get());
    config_to_state(goal, g.get());
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(s, g);
    // Any solution satisfies this objective, so PRMstar and BITstar stop at their first one.
    auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
    objective->setCostThreshold(objective->infiniteCost());
    pdef->setOptimizationObjective(objective);

    ob::PlannerPtr planner = make_planner(config.planner, si);
    planner->setProblemDefinition(pdef);
    planner->setup();
    const ob::PlannerTerminationCondition stop_flag(
        [interrupt] { return interrupt != nullptr && interrupt->load(); });
    const ob::PlannerTerminationCondition ptc = ob::plannerOrTerminationCondition(
        ob::plannerOrTerminationCondition(ob::timedPlannerTerminationCondition(config.time_limit),
                                          stop_flag),
        ob::exactSolnPlannerTerminationCondition(pdef));

    const auto t0 = clock::now();
    const OracleCounters before = oracle_counters();  // OMPL's planners run in this thread
    const ob::PlannerStatus status = planner->solve(ptc);
    st.search_seconds = std::chrono::duration<double>(clock::now() - t0).count();
    const OracleCounters& after = oracle_counters();
    st.extend.oracle_queries = after.queries - before.queries;
    st.extend.oracle_spheres = after.sphere_tests - before.sphere_tests;
    st.extend.oracle_points = after.points - before.points;
    st.extend.oracle_reused_points = after.reused_points - before.reused_points;

    ob::PlannerData data(si);
    planner->getPlannerData(data);
    st.nodes = data.numVertices();
    if (auto* bit = dynamic_cast<og::BITstar*>(planner.get())) st.iterations = bit->numIterations();

    if (status == ob::PlannerStatus::EXACT_SOLUTION && pdef->hasExactSolution()) {
      const auto* path = pdef->getSolutionPath()->as<og::PathGeometric>();
      result.path.push_back(start);
      for (std::size_t i = 1; i < path->getStateCount(); ++i)
        append_motion(*space, validity, path->getState(i - 1), path->getState(i),
                      config.path_resolution, result.path);
      result.path.back() = goal;  // the goal state up to the conversions' rounding
      result.status = PlanStatus::kExactSolution;
      result.message = config.planner + ": exact solution with " +
                       std::to_string(path->getStateCount()) + " states";
    } else if (interrupt && interrupt->load()) {
      result.status = PlanStatus::kAbort;
      result.message = config.planner + ": interrupted";
    } else if (status == ob::PlannerStatus::INVALID_START ||
               status == ob::PlannerStatus::INVALID_GOAL || status == ob::PlannerStatus::CRASH) {
      result.status = static_cast<PlanStatus>(static_cast<ob::PlannerStatus::StatusType>(status));
      result.message = config.planner + ": " + status.asString();
    } else {
      result.status = PlanStatus::kTimeout;
      result.message =
          config.planner + ": no exact solution within " + std::to_string(config.time_limit) + " s";
      if (pdef->hasApproximateSolution()) {
        st.best_goal_distance = pdef->getSolutionDifference();
        result.message +=
            " (approximate solution " + std::to_string(st.best_goal_distance) + " from the goal)";
      }
    }
  } catch (const ompl::Exception& e) {
    result.status = PlanStatus::kCrash;
    result.message = config.planner + ": OMPL exception: " + e.what();
  }
  return result;
}

}  // namespace cmg
