#include "sim/replay.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/stop_flag.h"
#include "planner/search/disassembly_test.h"
#include "sim/fcl_check.h"
#include "sim/mujoco_scene.h"

namespace cmg::sim {
namespace {

// True when every vertex of `part` at pose a lies within `tolerance` of a vertex at pose b and
// the other way round: the part occupies the same place (a symmetry maps one onto the other).
// Vertices binned in cells of `tolerance`, so each look-up reads 27 cells.
bool same_place(const Mesh& part, const Pose& a, const Pose& b, double tolerance) {
  if (part.vertices.empty() || !(tolerance > 0)) return false;
  auto covered = [&](const Eigen::Isometry3d& from, const Eigen::Isometry3d& to) {
    std::unordered_map<std::uint64_t, std::vector<Eigen::Vector3d>> cells;
    auto key = [&](const Eigen::Vector3d& x, int dx, int dy, int dz) {
      const auto c = [&](double v, int d) {
        return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / tolerance)) +
                                          d) &
               0x1fffffULL;
      };
      return (c(x.x(), dx) << 42) | (c(x.y(), dy) << 21) | c(x.z(), dz);
    };
    for (const auto& v : part.vertices) {
      const Eigen::Vector3d x = to * v;
      cells[key(x, 0, 0, 0)].push_back(x);
    }
    for (const auto& v : part.vertices) {
      const Eigen::Vector3d x = from * v;
      bool found = false;
      for (int dx = -1; dx <= 1 && !found; ++dx)
        for (int dy = -1; dy <= 1 && !found; ++dy)
          for (int dz = -1; dz <= 1 && !found; ++dz) {
            const auto it = cells.find(key(x, dx, dy, dz));
            if (it == cells.end()) continue;
            for (const auto& y : it->second)
              if ((x - y).norm() <= tolerance) {
                found = true;
                break;
              }
          }
      if (!found) return false;
    }
    return true;
  };
  return covered(a.isometry(), b.isometry()) && covered(b.isometry(), a.isometry());
}

using clock = std::chrono::steady_clock;

double seconds_since(clock::time_point t0) {
  return std::chrono::duration<double>(clock::now() - t0).count();
}

// Per-component timings are CPU time of the calling thread: wall time means little on a shared
// machine with several threads.
double thread_cpu() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

bool same_pose(const Pose& a, const Pose& b) {
  return a.position == b.position && a.orientation.coeffs() == b.orientation.coeffs();
}

std::string where(const PoseCheck& p) {
  char b[64];
  if (p.source_index >= 0)
    std::snprintf(b, sizeof b, "pose %d (path pose %d)", p.index, p.source_index);
  else
    std::snprintf(b, sizeof b, "pose %d (interpolated)", p.index);
  return b;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.5g", v);
  return b;
}

// Agreement of two per-pose values, compared only where one of them is near contact.
Agreement compare(const std::vector<PoseCheck>& poses, const char* a, const char* b,
                  double PoseCheck::*va, double PoseCheck::*vb, double near, double tol,
                  std::vector<char>& flagged) {
  Agreement g{a, b};
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double x = std::min(poses[i].*va, near), y = std::min(poses[i].*vb, near);
    if (x >= near && y >= near) continue;
    ++g.compared;
    const double d = x - y;
    g.mean_abs += std::abs(d);
    g.bias += d;
    g.max_abs = std::max(g.max_abs, std::abs(d));
    if (std::abs(d) > tol) {
      ++g.disagreements;
      flagged[i] = 1;
    }
  }
  if (g.compared) g.mean_abs /= g.compared, g.bias /= g.compared;
  return g;
}

// The deepest pose of each checker (r.poses must not be empty).
struct Deepest {
  std::vector<PoseCheck>::const_iterator sdf, fcl, mujoco;
};
Deepest deepest_poses(ReplayReport& r) {
  auto worst = [&](double PoseCheck::*v) {
    return std::min_element(r.poses.cbegin(), r.poses.cend(),
                            [&](const PoseCheck& a, const PoseCheck& b) { return a.*v < b.*v; });
  };
  const Deepest d{worst(&PoseCheck::sdf), worst(&PoseCheck::fcl), worst(&PoseCheck::mujoco)};
  r.max_penetration_sdf = std::max(0.0, -d.sdf->sdf);
  r.max_penetration_fcl = std::max(0.0, -d.fcl->fcl);
  r.max_penetration_mujoco = std::max(0.0, -d.mujoco->mujoco);
  return d;
}

void judge(ReplayReport& r, const PreparedProblem& p, const ReplayConfig& c) {
  const double tiny = 1e-12;
  const Deepest deepest = deepest_poses(r);
  const auto ws = deepest.sdf, wf = deepest.fcl, wm = deepest.mujoco;
  if (ws->sdf < -r.delta - tiny)
    r.failures.push_back("SDF: F(q) = " + num(ws->sdf) + " at " + where(*ws) +
                         " is below -delta = " + num(-r.delta));
  // FCL's and MuJoCo's depths come from the convex pieces, so the pieces' bulge is allowed on top
  // of delta. Beyond that, the exact point depth decides (review_piece_depths).
  const PointDepthReview& v = r.point_review;
  if (v.beyond_delta > 0)
    r.failures.push_back("exact point depth " + num(-v.worst_clearance) + " at " +
                         where(r.poses[v.worst_pose]) + " exceeds delta = " + num(r.delta) + " (" +
                         std::to_string(v.beyond_delta) + " of " + std::to_string(v.examined) +
                         " examined poses beyond delta)");
  if (v.refined_beyond_delta > 0)
    r.failures.push_back("exact point depth " + num(-v.refined_worst_clearance) + " between " +
                         where(r.poses[v.refined_worst_after]) + " and the next pose (at " +
                         num(v.refined_worst_t) + " of the motion) exceeds delta = " +
                         num(r.delta) + " (" + std::to_string(v.refined_beyond_delta) + " of " +
                         std::to_string(v.refined_poses) + " interpolants beyond delta)");
  auto piece_depth = [&](const char* who, double depth, const PoseCheck& at) {
    const std::string s = std::string(who) + ": penetration " + num(depth) + " at " + where(at) +
                          " exceeds delta + piece bulge = " + num(r.allowance_pieces);
    if (!v.ran)
      r.failures.push_back(s);
    else if (v.confirmed_pose >= 0)
      r.failures.push_back(s + "; the exact point depth confirms it: " +
                           num(-r.poses[v.confirmed_pose].point_depth) + " at " +
                           where(r.poses[v.confirmed_pose]));
    else
      r.warnings.push_back(
          s + ", but at all " + std::to_string(v.piece_flagged) +
          " such poses the deepest surface point is within delta: the pieces' separating "
          "translation overstates the point depth there");
  };
  if (wf->fcl < -r.allowance_pieces - tiny) piece_depth("FCL", -wf->fcl, *wf);
  if (wm->mujoco < -r.allowance_pieces - tiny) piece_depth("MuJoCo", -wm->mujoco, *wm);
  const Pose& goal = p.normalized.goal;
  const Pose& last = r.poses.back().pose;
  const double end_error = (last.position - goal.position).norm();
  const double end_rotation = last.orientation.angularDistance(goal.orientation);
  if (c.goal_test == "none") {
    if (end_error > c.dynamic_config.goal_tolerance ||
        end_rotation > c.dynamic_config.goal_rotation_tolerance)
      r.warnings.push_back("the path ends " + num(end_error) + " (" + num(end_rotation) +
                           " rad) from the problem's goal (not judged: goal test none; --goal-test pose "
                           "judges it)");
  } else if (c.goal_test == "disassembled") {
    if (!DisassemblyTest(p.normalized.static_part, p.normalized.moving_part)
             .disassembled(last.isometry()))
      r.failures.push_back(
          "the path ends with the parts not disassembled (convex hulls overlap "
          "or a bounding box holds the other)");
  } else if (end_error > c.dynamic_config.goal_tolerance ||
             end_rotation > c.dynamic_config.goal_rotation_tolerance) {
    // A symmetric part can end turned against the goal pose and still fill the goal's place
    // (OMPL.app's shipped Twistycool path ends a half-turn about y from its cfg goal).
    if (same_place(p.normalized.moving_part, last, goal, c.dynamic_config.goal_tolerance))
      r.warnings.push_back("the path ends " + num(end_error) + " (" + num(end_rotation) +
                           " rad) from the problem's goal pose, but there the moving part fills "
                           "the goal's place (every vertex within " +
                           num(c.dynamic_config.goal_tolerance) +
                           " of one at the goal): a symmetry of the part");
    else
      r.failures.push_back("the path ends " + num(end_error) + " (" + num(end_rotation) +
                           " rad) from the problem's goal");
  }
  const Pose& start = p.normalized.start;
  if ((r.poses.front().pose.position - start.position).norm() > c.dynamic_config.goal_tolerance)
    r.warnings.push_back("the path does not begin at the problem's start");
  if (r.dynamic.ran) {
    if (!r.dynamic.reached_goal)
      r.failures.push_back(
          r.dynamic.diverged
              ? "dynamic: the simulation diverged at t = " + num(r.dynamic.sim_time) +
                    " s (MuJoCo found the state unstable and reset it)"
          : r.dynamic.stuck
              ? "dynamic: the part got stuck at pose " + std::to_string(r.dynamic.stuck_pose)
              : "dynamic: the part ended " + num(r.dynamic.final_translation_error) +
                    " from the goal");
    if (r.dynamic.max_penetration > r.allowance_pieces + tiny) {
      const std::string s = "dynamic: penetration " + num(r.dynamic.max_penetration) +
                            " exceeds delta + piece bulge = " + num(r.allowance_pieces);
      if (!v.ran || v.dynamic_flagged == 0)
        r.failures.push_back(s);
      else if (v.dynamic_beyond_delta > 0)
        r.failures.push_back(
            s + "; the exact point depth confirms it: " + num(-v.dynamic_worst_clearance) +
            " before " + where(r.poses[v.dynamic_worst_pose]));
      else
        r.warnings.push_back(s + ", but at the part's pose of all " +
                             std::to_string(v.dynamic_flagged) +
                             " such contacts the deepest surface point is within delta (at most " +
                             num(-v.dynamic_worst_clearance) + ")");
    }
    if (r.dynamic.contact_overflows)
      r.warnings.push_back("dynamic: MuJoCo's contact buffer overflowed in " +
                           std::to_string(r.dynamic.contact_overflows) + " steps");
  }
  if (r.strict) {
    const CertificationReport& s = r.certificate;
    if (s.colliding_poses > 0)
      r.failures.push_back("strict: FCL finds the parts touching or intersecting at " +
                           std::to_string(s.colliding_poses) + " path poses (first: line " +
                           std::to_string(s.first_colliding_pose + 1) + ")");
    if (s.colliding_motions > 0)
      r.failures.push_back("strict: FCL finds a contact along " +
                           std::to_string(s.colliding_motions) + " motions (first: from line " +
                           std::to_string(s.first_colliding_motion + 1) + " to the next, at " +
                           num(s.first_collision_t) + " of it)");
    if (s.start_nested)
      r.failures.push_back("strict: at the first pose one part lies inside the other");
  }
  r.verdict = r.failures.empty() ? "pass" : "fail";
}

// The statistics of the poses checked so far, and no verdict.
void mark_interrupted(ReplayReport& r, const std::string& what) {
  if (!r.poses.empty()) deepest_poses(r);
  r.verdict = "interrupted";
  r.failures.push_back("interrupted " + what + ": no verdict");
}

// The exact point depth between checked poses, on the motions (lerp + slerp, as consumers
// interpolate) next to each examined pose deeper than refine_above x delta: an 08862 path that
// passed at its checked poses (0.9994 delta at most) went 1.003 delta deep between two of them
// (commit df62e46). Each sample's depth is a lower bound on the pose's, so an interpolant beyond
// delta is a real excess. Returns false when the interrupt stopped it.
bool refine_between_poses(ReplayReport& r, const ReplayConfig& c, const PointDepth& depth,
                          const std::vector<int>& examined, const std::atomic<bool>* interrupt) {
  PointDepthReview& v = r.point_review;
  v.refine_steps = c.point_refine_steps;
  v.refine_above = c.point_refine_above;
  if (c.point_refine_steps < 2) return true;
  const double tiny = 1e-12;
  std::vector<int> after;  // motion k goes from pose k to pose k + 1
  for (const int i : examined)
    if (r.poses[i].point_depth < -c.point_refine_above * r.delta) {
      if (i > 0) after.push_back(i - 1);
      if (i + 1 < static_cast<int>(r.poses.size())) after.push_back(i);
    }
  std::sort(after.begin(), after.end());
  after.erase(std::unique(after.begin(), after.end()), after.end());
  const int inner = c.point_refine_steps - 1, n = static_cast<int>(after.size()) * inner;
  std::vector<double> clearance(n, std::numeric_limits<double>::quiet_NaN());
#pragma omp parallel for schedule(dynamic, 4) \
    num_threads(c.threads > 0 ? c.threads : omp_get_max_threads())
  for (int k = 0; k < n; ++k) {
    if (stop_requested(interrupt)) continue;
    const double t = static_cast<double>(k % inner + 1) / c.point_refine_steps;
    const Pose q =
        interpolate(r.poses[after[k / inner]].pose, r.poses[after[k / inner] + 1].pose, t);
    clearance[k] = depth.at(q.isometry()).clearance;
  }
  v.refined_motions = static_cast<int>(after.size());
  for (int k = 0; k < n; ++k) {
    if (std::isnan(clearance[k])) continue;
    ++v.refined_poses;
    v.refined_beyond_delta += clearance[k] < -r.delta - tiny;
    if (clearance[k] < v.refined_worst_clearance) {
      v.refined_worst_clearance = clearance[k];
      v.refined_worst_after = after[k / inner];
      v.refined_worst_t = static_cast<double>(k % inner + 1) / c.point_refine_steps;
    }
  }
  return v.refined_poses == n;
}

// Exact point depth at every pose some checker reads deeper than below x delta (in parallel);
// the piece-flagged poses are among them, since the allowance (>= delta) exceeds below x delta.
// Returns false when the interrupt stopped it, with only the measured poses counted as examined.
bool review_point_depths(ReplayReport& r, const PreparedProblem& p, const ReplayConfig& c,
                         const std::atomic<bool>* interrupt) {
  const double tiny = 1e-12, piece_limit = -r.allowance_pieces - tiny;
  const double examine = -c.point_check_below * r.delta;
  auto piece = [](const PoseCheck& pc) { return std::min(pc.fcl, pc.mujoco); };
  PointDepthReview& v = r.point_review;
  v.below = c.point_check_below;
  std::vector<int> todo;
  for (const auto& pc : r.poses) {
    v.piece_flagged += piece(pc) < piece_limit;
    if (std::min(pc.sdf, piece(pc)) < examine) todo.push_back(pc.index);
  }
  std::vector<int> dyn;  // dynamic intervals whose contact is beyond the allowance
  if (r.dynamic.ran)
    for (const auto& pc : r.poses)
      if (pc.dynamic_min_dist < piece_limit) dyn.push_back(pc.index);
  v.dynamic_flagged = static_cast<int>(dyn.size());
  if (c.point_depth.area_samples <= 0 || (todo.empty() && dyn.empty())) return true;
  const auto t0 = clock::now();
  const PointDepth depth(p.normalized.static_part, p.normalized.moving_part, c.point_depth);
  v.ran = true;
  v.area_samples = c.point_depth.area_samples;
  v.points = depth.points();
  // Kinematic poses first, then the dynamic run's: one parallel loop over both.
  std::vector<std::pair<int, bool>> jobs;
  for (const int i : todo) jobs.emplace_back(i, false);
  for (const int i : dyn) jobs.emplace_back(i, true);
  const int n = static_cast<int>(jobs.size());
#pragma omp parallel for schedule(dynamic, 4) \
    num_threads(c.threads > 0 ? c.threads : omp_get_max_threads())
  for (int k = 0; k < n; ++k) {
    if (stop_requested(interrupt)) continue;  // the rest stay NaN (not examined)
    PoseCheck& pc = r.poses[jobs[k].first];
    if (jobs[k].second)
      pc.dynamic_point_depth = depth.at(pc.dynamic_deepest.isometry()).clearance;
    else
      pc.point_depth = depth.at(pc.pose.isometry()).clearance;
  }
  // Interrupted: keep the measured poses only (the others stay NaN).
  const std::size_t jobs_run = todo.size() + dyn.size();
  todo.erase(std::remove_if(todo.begin(), todo.end(),
                            [&](int i) { return std::isnan(r.poses[i].point_depth); }),
             todo.end());
  dyn.erase(std::remove_if(dyn.begin(), dyn.end(),
                           [&](int i) { return std::isnan(r.poses[i].dynamic_point_depth); }),
            dyn.end());
  const bool complete = todo.size() + dyn.size() == jobs_run;
  v.examined = static_cast<int>(todo.size());
  for (const int i : dyn) {
    const double d = r.poses[i].dynamic_point_depth;
    v.dynamic_beyond_delta += d < -r.delta - tiny;
    if (d < v.dynamic_worst_clearance) {
      v.dynamic_worst_clearance = d;
      v.dynamic_worst_pose = i;
    }
  }
  double deepest_piece = 0.0;
  for (const int i : todo) {
    const PoseCheck& pc = r.poses[i];
    if (pc.point_depth < v.worst_clearance) {
      v.worst_clearance = pc.point_depth;
      v.worst_pose = i;
    }
    const bool beyond = pc.point_depth < -r.delta - tiny;
    v.beyond_delta += beyond;
    if (beyond && piece(pc) < piece_limit && piece(pc) < deepest_piece) {
      deepest_piece = piece(pc);
      v.confirmed_pose = i;
    }
  }
  const bool done = complete && refine_between_poses(r, c, depth, todo, interrupt);
  v.seconds = seconds_since(t0);
  return done;
}

void set_mujoco(PoseCheck& pc, const ContactSummary& cs, double margin) {
  pc.contacts = cs.contacts;
  pc.mujoco = cs.contacts ? cs.min_dist : margin;
}

// MuJoCo again at the poses whose contacts overflowed the buffer, each round with a model whose
// buffer holds what the narrowphase found there (+25%, at least twice the last), until none
// overflows: a buffer size never decides a verdict. Returns false when the interrupt stopped it.
bool recheck_overflowed(ReplayReport& r, std::vector<int> todo, std::vector<long>& found,
                        const ReplayConfig& c, int threads, const std::atomic<bool>* interrupt) {
  while (!todo.empty()) {
    if (stop_requested(interrupt)) return false;
    long need = 0;
    for (const int i : todo) need = std::max(need, found[i]);
    const long size = std::max(need + need / 4 + 1, 2L * r.scene.nconmax);
    if (size > kMaxContactBuffer)
      throw SimError("MuJoCo: " + std::to_string(need) + " contacts at " + where(r.poses[todo[0]]) +
                     " need a contact buffer beyond " + std::to_string(kMaxContactBuffer) +
                     " (528 bytes each per thread)");
    r.scene.nconmax = static_cast<int>(size);
    const MujocoModel model(resize_mjcf(r.scene.xml, r.scene.nconmax, r.scene.njmax));
    ++r.capacity.rebuilds;
    r.capacity.rechecked_poses += static_cast<int>(todo.size());
    const int n = static_cast<int>(todo.size());
    std::vector<char> again(n, 0);
    std::exception_ptr error;
#pragma omp parallel num_threads(std::min(threads, n))
    {
      try {
        MujocoKinematic kin(model);
#pragma omp for schedule(dynamic, 1)
        for (int k = 0; k < n; ++k) {
          PoseCheck& pc = r.poses[todo[k]];
          const ContactSummary cs = kin.check(pc.pose);
          set_mujoco(pc, cs, c.mjcf.margin);
          found[todo[k]] = cs.found;
          again[k] = cs.overflow;
        }
      } catch (...) {
#pragma omp critical
        error = std::current_exception();
      }
    }
    if (error) std::rethrow_exception(error);
    std::vector<int> next;
    for (int k = 0; k < n; ++k)
      if (again[k]) next.push_back(todo[k]);
    todo = std::move(next);
  }
  return true;
}

}  // namespace

std::vector<PoseCheck> poses_to_check(const PreparedProblem& p, const Path& path,
                                      const ReplayConfig& c) {
  if (path.poses.empty()) throw InputError("replay: the path has no poses");
  const auto& norm = p.normalized.normalization;
  const Path dense = c.max_step > 0 ? densify(path, norm.to_input_length(c.max_step),
                                              c.max_rotation > 0 ? c.max_rotation : 1e9)
                                    : path;
  std::vector<PoseCheck> out(dense.poses.size());
  std::size_t j = 0;
  for (std::size_t i = 0; i < dense.poses.size(); ++i) {
    out[i].index = static_cast<int>(i);
    if (j < path.poses.size() && same_pose(dense.poses[i], path.poses[j]))
      out[i].source_index = static_cast<int>(j++);
    out[i].pose = norm.to_normalized(dense.poses[i]);
  }
  return out;
}

ReplayReport replay_path(const PreparedProblem& p, const Path& path, const ReplayConfig& c,
                         const std::atomic<bool>* interrupt) {
  // Checked here, not only by the CLI: a library caller's typo must not silently judge the
  // path's end against the goal pose.
  if (!is_replay_goal_test(c.goal_test))
    throw InputError("replay: unknown goal_test '" + c.goal_test +
                     "' (expected 'pose', 'disassembled' or 'none')");
  // The checkers judge the parts' surfaces: an oracle raised by strict planning's offset would
  // read every pose deeper than it is (and the point-depth review would go looking for depths
  // that are not there).
  if (p.oracle && p.oracle->config().offset != 0.0)
    throw std::invalid_argument("replay_path: the oracle's offset must be 0 (it is " +
                                std::to_string(p.oracle->config().offset) +
                                "); a strict plan's margin is not part of the proof");
  ReplayReport r;
  if (p.interrupted) {  // Ctrl-C ended a grid build of the set-up: there is nothing to check with
    r.path_poses = static_cast<int>(path.poses.size());
    r.scale = p.normalized.normalization.scale;
    r.problem = {{"name", p.problem.name}, {"file", p.problem.source_file.string()}};
    mark_interrupted(r, "while building the SDF grids");
    return r;
  }
  r.poses = poses_to_check(p, path, c);
  if (c.dynamic) {
    // Before any check: --speed 1e-20 or --timestep 1e-20 ran for ever (killed after 120 s).
    const double dt = c.mjcf.timestep;
    const double duration =
        dynamic_arrival_times(r.poses, c.dynamic_config, dt).back() + c.dynamic_config.settle_time;
    if (!(duration / dt <= kMaxDynamicSteps)) {
      char what[320];
      std::snprintf(what, sizeof what,
                    "the dynamic run would take %.3g time steps of %g s (the target follows the "
                    "path in %.3g s at %g units/s and %g rad/s), more than %.0e: raise the speeds "
                    "or the time step",
                    duration / dt, dt, duration, c.dynamic_config.speed,
                    c.dynamic_config.angular_speed, kMaxDynamicSteps);
      throw InputError(what);
    }
  }
  r.path_poses = static_cast<int>(path.poses.size());
  r.delta = p.oracle->config().delta;
  r.scale = p.normalized.normalization.scale;
  r.problem = {{"name", p.problem.name}, {"file", p.problem.source_file.string()}};

  auto t0 = clock::now();
  const Decomposition ds = decompose_cached(p.normalized.static_part, c.decomposition, c.cache_dir);
  const Decomposition dm = decompose_cached(p.normalized.moving_part, c.decomposition, c.cache_dir);
  r.decomposition_seconds = seconds_since(t0);
  r.static_fidelity = ds.fidelity;
  r.moving_fidelity = dm.fidelity;
  r.allowance_pieces = r.delta + ds.fidelity.max_bulge + dm.fidelity.max_bulge;

  t0 = clock::now();
  double radius = 0.0;
  for (const auto& v : p.normalized.moving_part.vertices) radius = std::max(radius, v.norm());
  char comment[512];
  std::snprintf(comment, sizeof comment,
                "cmg replay model of '%s' (%s), in normalized units: 1 unit = %.9g input units.\n"
                "Static part: %zu convex pieces (fixed). Moving part: %zu pieces on the free body "
                "'moving', drawn by the mocap body 'target' through the weld 'drag'.",
                p.problem.name.c_str(), p.problem.source_file.string().c_str(), 1.0 / r.scale,
                ds.pieces.size(), dm.pieces.size());
  r.scene = make_mjcf(ds.pieces, dm.pieces, r.poses.front().pose, radius, c.mjcf, comment);
  if (!c.mjcf_file.empty()) write_file_atomic(c.mjcf_file, r.scene.xml);
  set_mesh_narrowphase(c.narrowphase);
  r.narrowphase = narrowphase_name(c.narrowphase);
  const MujocoModel model(r.scene.xml);
  const FclChecker fcl(p.normalized.static_part, p.normalized.moving_part, ds.pieces, dm.pieces);
  r.model_seconds = seconds_since(t0);

  t0 = clock::now();
  const int n = static_cast<int>(r.poses.size());
  const int threads = c.threads > 0 ? c.threads : omp_get_max_threads();
  std::exception_ptr error;
  double t_sdf = 0, t_mj = 0, t_fcl = 0;
  std::vector<char> checked(r.poses.size(), 0), overflowed(r.poses.size(), 0);
  std::vector<long> found(r.poses.size(), 0);
  r.capacity.initial_nconmax = model.nconmax();
#pragma omp parallel num_threads(threads) reduction(+ : t_sdf, t_mj, t_fcl)
  {
    try {
      MujocoKinematic kin(model);
#pragma omp for schedule(dynamic, 4)
      for (int i = 0; i < n; ++i) {
        if (stop_requested(interrupt)) continue;
        PoseCheck& pc = r.poses[i];
        const Eigen::Isometry3d iso = pc.pose.isometry();
        double t = thread_cpu();
        pc.sdf = p.oracle->combined_clearance(iso);
        t_sdf += thread_cpu() - t;
        t = thread_cpu();
        const ContactSummary cs = kin.check(pc.pose);
        t_mj += thread_cpu() - t;
        set_mujoco(pc, cs, c.mjcf.margin);
        found[i] = cs.found;
        overflowed[i] = cs.overflow;
        t = thread_cpu();
        const FclResult fr = fcl.check(iso);
        t_fcl += thread_cpu() - t;
        pc.fcl = fr.value;
        pc.fcl_overlap = fr.overlapping;
        checked[i] = 1;
      }
    } catch (...) {
#pragma omp critical
      error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  std::vector<int> overflow_poses;
  for (int i = 0; i < n; ++i)
    if (overflowed[i] && checked[i]) overflow_poses.push_back(i);
  const bool rechecked = recheck_overflowed(r, overflow_poses, found, c, threads, interrupt);
  for (int i = 0; i < n; ++i)
    if (checked[i]) r.capacity.most_contacts = std::max(r.capacity.most_contacts, found[i]);
  r.kinematic_seconds = seconds_since(t0);
  r.sdf_seconds = t_sdf;
  r.mujoco_seconds = t_mj;
  r.fcl_seconds = t_fcl;
  // (A flag set after the last pose is seen by the next stage instead.)
  if (!rechecked)  // those poses' MuJoCo values are incomplete: not checked
    for (const int i : overflow_poses) checked[i] = 0;
  if (stop_requested(interrupt) && std::find(checked.begin(), checked.end(), 0) != checked.end()) {
    std::vector<PoseCheck> done;
    for (std::size_t i = 0; i < r.poses.size(); ++i)
      if (checked[i]) done.push_back(r.poses[i]);
    const std::string what = "after " + std::to_string(done.size()) + " of " +
                             std::to_string(r.poses.size()) +
                             " poses checked by SDF, MuJoCo and FCL";
    r.poses = std::move(done);
    mark_interrupted(r, what);
    r.scene.xml.clear();
    return r;
  }

  std::vector<char> flagged(r.poses.size(), 0);
  const double near = c.near, tol = c.tolerance;
  r.agreement.push_back(
      compare(r.poses, "sdf", "fcl", &PoseCheck::sdf, &PoseCheck::fcl, near, tol, flagged));
  r.agreement.push_back(
      compare(r.poses, "mujoco", "fcl", &PoseCheck::mujoco, &PoseCheck::fcl, near, tol, flagged));
  r.agreement.push_back(
      compare(r.poses, "sdf", "mujoco", &PoseCheck::sdf, &PoseCheck::mujoco, near, tol, flagged));
  for (std::size_t i = 0; i < r.poses.size(); ++i) {
    r.poses[i].disagree = flagged[i];
    r.disagreements += flagged[i];
  }

  r.scene.xml.clear();
  if (c.dynamic && stop_requested(interrupt)) {
    mark_interrupted(r, "before the dynamic run (every pose checked by SDF, MuJoCo and FCL)");
    return r;
  }
  if (c.dynamic) {
    MjcfConfig dyn = c.mjcf;
    dyn.margin = c.dynamic_config.margin;
    const MjcfScene scene = make_mjcf(ds.pieces, dm.pieces, r.poses.front().pose, radius, dyn, "");
    r.dynamic = run_dynamic(scene.xml, r.poses,
                            c.goal_test != "pose" ? r.poses.back().pose : p.normalized.goal,
                            c.dynamic_config, interrupt);
    if (r.dynamic.interrupted) {
      char at[96];
      std::snprintf(at, sizeof at,
                    "in the dynamic run at t = %.3g s (every pose checked kinematically)",
                    r.dynamic.sim_time);
      mark_interrupted(r, at);
      return r;
    }
  }
  if (!review_point_depths(r, p, c, interrupt)) {
    mark_interrupted(r, "in the point-depth review (" + std::to_string(r.point_review.examined) +
                            " poses measured)");
    return r;
  }
  if (c.strict) {
    // The file's poses and the motions between them: the densified poses above lie on those.
    std::vector<Pose> normalized;
    for (const Pose& pose : path.poses)
      normalized.push_back(p.normalized.normalization.to_normalized(pose));
    // Along the motion the file's frame interpolates (OMPL.app's: its vertex mean moves straight).
    const PathCertifier certifier(
        p.normalized.static_part, p.normalized.moving_part,
        p.normalized.normalization.to_moving_normalized(path.frame.offset));
    CertifierConfig cc = c.certify;
    cc.threads = threads;
    r.strict = true;
    r.certificate = certifier.certify(normalized, cc, interrupt);
    if (r.certificate.interrupted) {
      mark_interrupted(r, "in the strict FCL certificate");
      return r;
    }
  }
  judge(r, p, c);
  return r;
}

}  // namespace cmg::sim
