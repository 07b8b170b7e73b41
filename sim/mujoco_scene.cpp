#include "sim/mujoco_scene.h"

#include <mujoco/mujoco.h>

#include <chrono>
#include <cstring>
#include <mutex>

namespace cmg::sim {
namespace {

// MuJoCo's default error handler prints "Press Enter to exit" and calls exit(); its warnings go
// to stdout, where they would corrupt JSON output. Errors become exceptions (x86-64 unwinds through
// MuJoCo's C frames); warnings are counted in mjData.warning anyway, so they are dropped here.
[[noreturn]] void throw_error(const char* msg) {
  throw SimError(std::string("MuJoCo: ") + msg);
}
void ignore_warning(const char*) {}

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_error;
    mju_user_warning = ignore_warning;
  });
}

}  // namespace

MujocoModel::MujocoModel(const std::string& xml) {
  install_handlers();
  use_default_narrowphase();
  const auto t0 = std::chrono::steady_clock::now();
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* name = "cmg_replay.xml";
  if (mj_makeEmptyFileVFS(&vfs, name, static_cast<int>(xml.size())) != 0) {
    mj_deleteVFS(&vfs);
    throw SimError("MuJoCo: cannot allocate the model file in the VFS");
  }
  std::memcpy(vfs.filedata[vfs.nfile - 1], xml.data(), xml.size());
  char error[2000] = "";
  model_ = mj_loadXML(name, &vfs, error, sizeof error);
  mj_deleteVFS(&vfs);
  if (!model_) throw SimError(std::string("MuJoCo could not load the model: ") + error);
  moving_body_ = mj_name2id(model_, mjOBJ_BODY, "moving");
  const int target = mj_name2id(model_, mjOBJ_BODY, "target");
  target_mocap_ = target >= 0 ? model_->body_mocapid[target] : -1;
  if (moving_body_ < 0) {
    mj_deleteModel(model_);
    throw SimError("MuJoCo model has no body named 'moving'");
  }
  first_moving_geom_ = model_->ngeom;
  for (int g = 0; g < model_->ngeom; ++g)
    if (model_->body_rootid[model_->geom_bodyid[g]] == moving_body_) {
      first_moving_geom_ = g;
      break;
    }
  load_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

MujocoModel::~MujocoModel() {
  if (model_) mj_deleteModel(model_);
}

int MujocoModel::nconmax() const {
  return model_->nconmax;
}
int MujocoModel::njmax() const {
  return model_->njmax;
}

ContactSummary summarize_contacts(const MujocoModel& model, const mjData* d) {
  ContactSummary s;
  const int split = model.first_moving_geom();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    // Only static-moving pairs; the model has no others, but keep the report honest.
    if ((c.geom1 < split) == (c.geom2 < split)) continue;
    ++s.contacts;
    if (c.dist < 0) ++s.penetrating;
    s.min_dist = std::min(s.min_dist, static_cast<double>(c.dist));
  }
  s.overflow = d->warning[mjWARN_CONTACTFULL].number > 0;
  return s;
}

MujocoKinematic::MujocoKinematic(const MujocoModel& model) : model_(model) {
  install_handlers();
  data_ = mj_makeData(model.get());
  if (!data_) throw SimError("MuJoCo: mj_makeData failed");
}

MujocoKinematic::~MujocoKinematic() {
  if (data_) mj_deleteData(data_);
}

ContactSummary MujocoKinematic::check(const Pose& pose) {
  const mjModel* m = model_.get();
  const int adr = m->jnt_qposadr[m->body_jntadr[model_.moving_body()]];
  mjtNum* q = data_->qpos + adr;
  q[0] = pose.position.x();
  q[1] = pose.position.y();
  q[2] = pose.position.z();
  q[3] = pose.orientation.w();
  q[4] = pose.orientation.x();
  q[5] = pose.orientation.y();
  q[6] = pose.orientation.z();
  data_->warning[mjWARN_CONTACTFULL].number = 0;
  mj_kinematics(m, data_);
  const long before = narrowphase_contacts();
  mj_collision(m, data_);
  ContactSummary s = summarize_contacts(model_, data_);
  s.found = narrowphase_contacts() - before;
  return s;
}

}  // namespace cmg::sim
