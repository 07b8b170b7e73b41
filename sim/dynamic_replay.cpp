// Dynamic replay: the mocap body 'target' moves along the path at a bounded speed and drags the
// free body through the weld 'drag'; contacts push back. What is recorded: how far the part lags
// (tracking error), how deep and how hard the contacts are, and where it ends.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "models/stop_flag.h"
#include "sim/mjcf.h"
#include "sim/mujoco_scene.h"
#include "sim/replay.h"

namespace cmg::sim {
namespace {

// One model at one capacity (contact buffer, constraint rows) and its data.
struct Sim {
  std::unique_ptr<MujocoModel> model;
  mjData* d = nullptr;
  explicit Sim(const std::string& xml) : model(std::make_unique<MujocoModel>(xml)) {
    d = mj_makeData(model->get());
    if (!d) throw SimError("MuJoCo: mj_makeData failed");
  }
  ~Sim() {
    if (d) mj_deleteData(d);
  }
  Sim(const Sim&) = delete;
  Sim& operator=(const Sim&) = delete;
};

// What a step starts from; restored into a larger model when the step overflowed.
struct StepState {
  double time = 0.0;
  std::vector<mjtNum> qpos, qvel, warmstart, mocap_pos, mocap_quat;
  void save(const mjModel* m, const mjData* d) {
    time = d->time;
    qpos.assign(d->qpos, d->qpos + m->nq);
    qvel.assign(d->qvel, d->qvel + m->nv);
    warmstart.assign(d->qacc_warmstart, d->qacc_warmstart + m->nv);
    mocap_pos.assign(d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
    mocap_quat.assign(d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  }
  void restore(mjData* d) const {
    d->time = time;
    std::copy(qpos.begin(), qpos.end(), d->qpos);
    std::copy(qvel.begin(), qvel.end(), d->qvel);
    std::copy(warmstart.begin(), warmstart.end(), d->qacc_warmstart);
    std::copy(mocap_pos.begin(), mocap_pos.end(), d->mocap_pos);
    std::copy(mocap_quat.begin(), mocap_quat.end(), d->mocap_quat);
  }
};

// Constraint rows the step's contacts need (pyramidal cones: 2 (condim - 1), condim 1: 1) plus
// the equality rows: what njmax must hold for none to be dropped.
int rows_needed(const mjModel* m, const mjData* d) {
  int rows = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.exclude != 0) continue;
    rows += c.dim == 1 ? 1 : m->opt.cone == mjCONE_PYRAMIDAL ? 2 * (c.dim - 1) : c.dim;
  }
  return rows + 6 * m->neq;
}

// MuJoCo 2.2.2's mjData for njmax rows (its dense constraint matrices and the stack sized with
// them), measured: 52.2 njmax^2 bytes.
double data_bytes(double njmax) {
  return 52.2 * njmax * njmax;
}

}  // namespace

std::vector<double> dynamic_arrival_times(const std::vector<PoseCheck>& poses,
                                          const DynamicConfig& c, double dt) {
  std::vector<double> t(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Pose& a = poses[i - 1].pose;
    const Pose& b = poses[i].pose;
    const double move = std::max((b.position - a.position).norm() / c.speed,
                                 a.orientation.angularDistance(b.orientation) / c.angular_speed);
    t[i] = t[i - 1] + std::max(move, dt);
  }
  return t;
}

DynamicResult run_dynamic(const std::string& xml, std::vector<PoseCheck>& poses, const Pose& goal,
                          const DynamicConfig& c, const std::atomic<bool>* interrupt) {
  const auto t0 = std::chrono::steady_clock::now();
  DynamicResult r;
  r.ran = true;
  auto sim = std::make_unique<Sim>(xml);
  const mjModel* m = sim->model->get();
  mjData* d = sim->d;
  if (sim->model->target_mocap() < 0)
    throw SimError("dynamic replay needs the model's target body");
  const int body = sim->model->moving_body();
  const int mocap = sim->model->target_mocap();
  const int qadr = m->jnt_qposadr[m->body_jntadr[body]];
  const double dt = m->opt.timestep;

  const std::vector<double> t = dynamic_arrival_times(poses, c, dt);
  auto set_target = [&](const Pose& p) {
    for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] = p.position[k];
    const auto& q = p.orientation;
    d->mocap_quat[4 * mocap + 0] = q.w();
    d->mocap_quat[4 * mocap + 1] = q.x();
    d->mocap_quat[4 * mocap + 2] = q.y();
    d->mocap_quat[4 * mocap + 3] = q.z();
  };
  const Pose& p0 = poses.front().pose;
  for (int k = 0; k < 3; ++k) d->qpos[qadr + k] = p0.position[k];
  d->qpos[qadr + 3] = p0.orientation.w();
  d->qpos[qadr + 4] = p0.orientation.x();
  d->qpos[qadr + 5] = p0.orientation.y();
  d->qpos[qadr + 6] = p0.orientation.z();
  set_target(p0);
  mj_forward(m, d);

  auto body_pose = [&] {
    Pose p;
    p.position = Eigen::Vector3d(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
    p.orientation = Eigen::Quaterniond(d->xquat[4 * body], d->xquat[4 * body + 1],
                                       d->xquat[4 * body + 2], d->xquat[4 * body + 3])
                        .normalized();
    return p;
  };

  const double end = t.back() + c.settle_time;
  std::size_t seg = 0, next_pose = 1;
  double interval_min = 1e300;
  Pose interval_deepest;
  poses.front().dynamic_tracking = 0.0;
  while (d->time < end) {
    if ((r.steps & 255) == 0 && stop_requested(interrupt)) {
      r.interrupted = true;
      break;
    }
    const double now = d->time + dt;
    while (seg + 1 < poses.size() && t[seg + 1] <= now) ++seg;
    const Pose target = seg + 1 < poses.size() ? interpolate(poses[seg].pose, poses[seg + 1].pose,
                                                             (now - t[seg]) / (t[seg + 1] - t[seg]))
                                               : poses.back().pose;
    set_target(target);
    const double before = d->time;
    // A step whose contacts overflow the buffer or the constraint rows is redone from its start
    // in a model with room for them: a capacity never drops a contact's force.
    StepState state;
    state.save(m, d);
    for (;;) {
      d->warning[mjWARN_CONTACTFULL].number = 0;
      d->warning[mjWARN_CNSTRFULL].number = 0;
      const long found_before = narrowphase_contacts();
      mj_step(m, d);
      const long found = narrowphase_contacts() - found_before;
      const bool contacts_full = d->warning[mjWARN_CONTACTFULL].number > 0;
      const bool rows_full = !contacts_full && d->warning[mjWARN_CNSTRFULL].number > 0;
      if (!contacts_full && !rows_full) break;
      int nconmax = m->nconmax, njmax = m->njmax;
      if (contacts_full)
        nconmax = static_cast<int>(
            std::min<long>(kMaxContactBuffer, std::max(found + found / 4 + 1, 2L * m->nconmax)));
      if (rows_full) {
        const int rows = rows_needed(m, d);
        njmax = std::max(rows + rows / 4 + 1, m->njmax + m->njmax / 2);
      }
      if (contacts_full && nconmax <= m->nconmax)
        throw SimError("dynamic replay: " + std::to_string(found) +
                       " contacts need a contact buffer beyond " +
                       std::to_string(kMaxContactBuffer));
      if (data_bytes(njmax) > kMaxDynamicDataBytes) {
        char why[400];
        std::snprintf(why, sizeof why,
                      "dynamic replay: %d active contacts at t = %.4g s need %d constraint rows, "
                      "an mjData of %.1f GB in MuJoCo 2.2 (about 52 bytes x rows^2), more than "
                      "the %.1f GB it may use: replay without --dynamic",
                      d->ncon, before, rows_needed(m, d), data_bytes(njmax) / 1e9,
                      kMaxDynamicDataBytes / 1e9);
        throw SimError(why);
      }
      auto larger = std::make_unique<Sim>(resize_mjcf(xml, nconmax, njmax));
      sim = std::move(larger);
      m = sim->model->get();
      d = sim->d;
      state.restore(d);
      ++r.capacity_rebuilds;
    }
    r.most_contacts = std::max(r.most_contacts, d->ncon);
    r.most_constraint_rows = std::max(r.most_constraint_rows, d->nefc);
    ++r.steps;
    if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
        d->warning[mjWARN_BADQPOS].number > 0 || !(d->time > before)) {
      r.diverged = true;
      r.sim_time = before;
      break;
    }
    const ContactSummary cs = summarize_contacts(*sim->model, d);
    r.contact_overflows += cs.overflow;
    if (cs.contacts) {
      // The body pose after mj_step is the one its contacts were found at (before integration).
      if (cs.min_dist < interval_min) interval_deepest = body_pose();
      interval_min = std::min(interval_min, cs.min_dist);
      r.max_penetration = std::max(r.max_penetration, -cs.min_dist);
    }
    for (int i = 0; i < d->ncon; ++i) {
      if (d->contact[i].efc_address < 0) continue;  // inactive: within the margin only
      mjtNum f[6];
      mj_contactForce(m, d, i, f);
      r.max_contact_force = std::max(r.max_contact_force, std::abs(f[0]));
    }
    const Pose now_pose = body_pose();
    const double lag = (now_pose.position - target.position).norm();
    const double turn = now_pose.orientation.angularDistance(target.orientation);
    r.max_tracking_translation = std::max(r.max_tracking_translation, lag);
    r.max_tracking_rotation = std::max(r.max_tracking_rotation, turn);
    while (next_pose < poses.size() && t[next_pose] <= d->time) {
      poses[next_pose].dynamic_tracking = lag;
      poses[next_pose].dynamic_min_dist = interval_min;
      poses[next_pose].dynamic_deepest = interval_deepest;
      interval_min = 1e300;
      ++next_pose;
    }
    if (lag > c.stuck_translation || turn > c.stuck_rotation) {
      r.stuck = true;
      r.stuck_pose = static_cast<int>(seg);
      break;
    }
  }
  r.final_pose = body_pose();
  r.final_translation_error = (r.final_pose.position - goal.position).norm();
  r.final_rotation_error = r.final_pose.orientation.angularDistance(goal.orientation);
  r.reached_goal = !r.stuck && !r.diverged && r.final_translation_error <= c.goal_tolerance &&
                   r.final_rotation_error <= c.goal_rotation_tolerance;
  if (!r.diverged) r.sim_time = d->time;
  r.nconmax = m->nconmax;
  r.njmax = m->njmax;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace cmg::sim
