// Dynamic replay: the mocap body 'target' moves along the path at a bounded speed and drags the
// free body through the weld 'drag'; contacts push back. What is recorded: how far the part lags
// (tracking error), how deep and how hard the contacts are, and where it ends.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "models/stop_flag.h"
#include "sim/mujoco_scene.h"
#include "sim/replay.h"

namespace cmg::sim {
namespace {

struct DataPtr {
  mjData* d;
  ~DataPtr() { mj_deleteData(d); }
};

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
  const MujocoModel model(xml);
  const mjModel* m = model.get();
  if (model.target_mocap() < 0) throw SimError("dynamic replay needs the model's target body");
  DataPtr data{mj_makeData(m)};
  mjData* d = data.d;
  const int body = model.moving_body();
  const int mocap = model.target_mocap();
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
    d->warning[mjWARN_CONTACTFULL].number = 0;
    const double before = d->time;
    mj_step(m, d);
    ++r.steps;
    if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
        d->warning[mjWARN_BADQPOS].number > 0 || !(d->time > before)) {
      r.diverged = true;
      r.sim_time = before;
      break;
    }
    const ContactSummary cs = summarize_contacts(model, d);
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
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace cmg::sim
