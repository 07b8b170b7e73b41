#pragma once
// MuJoCo 2.2 behind a small interface: load an MJCF string (errors become SimError instead of
// MuJoCo's default "print and exit"), and per-thread kinematic collision checks.
#include <memory>
#include <stdexcept>
#include <string>

#include "models/pose.h"

struct mjModel_;
struct mjData_;

namespace cmg::sim {

/// MuJoCo failed (model compile error, runtime error). Not an input error of the user's files.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// MuJoCo's mesh-mesh narrowphase: GJK + EPA (libccd, the default) or MuJoCo's built-in MPR,
/// whose depth can be far off for elongated pieces (sim/mujoco_collision.cpp). Process-wide.
enum class Narrowphase { kEpa, kMpr };
void set_mesh_narrowphase(Narrowphase n);
/// Installs EPA unless set_mesh_narrowphase was called (every MujocoModel does this).
void use_default_narrowphase();
const char* narrowphase_name(Narrowphase n);

class MujocoModel {
 public:
  /// Compiles the XML through MuJoCo's virtual file system. Throws SimError with MuJoCo's message.
  explicit MujocoModel(const std::string& xml);
  ~MujocoModel();
  MujocoModel(const MujocoModel&) = delete;
  MujocoModel& operator=(const MujocoModel&) = delete;

  const mjModel_* get() const { return model_; }
  int moving_body() const { return moving_body_; }
  int target_mocap() const { return target_mocap_; }            ///< -1 without a target
  int first_moving_geom() const { return first_moving_geom_; }  ///< geoms >= this are moving
  double load_seconds() const { return load_seconds_; }
  int nconmax() const;  ///< contact buffer of each mjData made from it
  int njmax() const;    ///< constraint rows of each mjData made from it

 private:
  mjModel_* model_ = nullptr;
  int moving_body_ = -1, target_mocap_ = -1, first_moving_geom_ = 0;
  double load_seconds_ = 0.0;
};

/// What mj_collision found between the two parts.
struct ContactSummary {
  double min_dist = 1e300;  ///< deepest contact (negative: penetration); 1e300 when none
  int contacts = 0;         ///< contacts within the margin
  int penetrating = 0;      ///< contacts with dist < 0
  bool overflow = false;    ///< the contact buffer was full (the count is a lower bound)
  /// Contacts the mesh-mesh narrowphase found, also those a full buffer dropped: the buffer
  /// size that holds them all.
  long found = 0;
};

/// Running count of the contacts the mesh-mesh narrowphase found on the calling thread (every
/// geom pair of our models is mesh-mesh): its difference over an mj_collision is what the
/// contact buffer needed, also when it overflowed (MuJoCo 2.2 tests every pair, full or not).
long narrowphase_contacts();

/// One thread's mjData for kinematic checks: set the pose, mj_kinematics, mj_collision.
class MujocoKinematic {
 public:
  explicit MujocoKinematic(const MujocoModel& model);
  ~MujocoKinematic();
  MujocoKinematic(const MujocoKinematic&) = delete;
  MujocoKinematic& operator=(const MujocoKinematic&) = delete;

  /// `pose` is the moving part's normalized pose (the free joint's qpos).
  ContactSummary check(const Pose& pose);

 private:
  const MujocoModel& model_;
  mjData_* data_ = nullptr;
};

/// Summarizes mjData's current contacts between static and moving geoms.
ContactSummary summarize_contacts(const MujocoModel& model, const mjData_* data);

}  // namespace cmg::sim
