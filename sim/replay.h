#pragma once
// Proving a path: every pose is checked by three independent means (the planner's SDF oracle,
// MuJoCo on convex pieces, FCL on the original meshes), optionally followed by a dynamic replay
// in which a mocap target drags the part along the path through a weld. All lengths are in
// normalized units (the planner's, where delta lives) unless a name says otherwise.
#include <atomic>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "models/path.h"
#include "planner/geometry/problem_setup.h"
#include "planner/postprocess/path_certifier.h"
#include "sim/convex_decomposition.h"
#include "sim/mjcf.h"
#include "sim/mujoco_scene.h"
#include "sim/point_depth.h"

namespace cmg::sim {

struct DynamicConfig {
  double speed = 0.2;                     ///< target translation speed (normalized units / s)
  double angular_speed = 0.5;             ///< target rotation speed (rad / s)
  double settle_time = 0.2;               ///< target held at the goal before judging (s)
  double goal_tolerance = 0.01;           ///< final translation error allowed
  double goal_rotation_tolerance = 0.02;  ///< final rotation error allowed (rad)
  double stuck_translation = 0.05;        ///< tracking error beyond which the part is stuck
  double stuck_rotation = 0.2;            ///< rad
  double margin = 0.005;  ///< contact margin of the dynamic model (fewer pairs: faster steps)
};

struct ReplayConfig {
  DecompositionConfig decomposition;
  MjcfConfig mjcf;
  DynamicConfig dynamic_config;
  bool dynamic = false;
  Narrowphase narrowphase = Narrowphase::kEpa;  ///< MuJoCo's mesh-mesh collision
  /// Exact point depth at the poses some checker reads deeper than point_check_below x delta
  /// (PointDepthReview); area_samples 0: off, and a piece depth beyond delta + bulge fails the
  /// path by itself.
  PointDepthConfig point_depth;
  double point_check_below = 0.8;
  /// Between the checked poses: each motion next to an examined pose whose exact point depth is
  /// deeper than point_refine_above x delta is measured again at point_refine_steps - 1 evenly
  /// spaced interpolants (0 or 1: off). A path's deepest point often lies between checked poses.
  int point_refine_steps = 8;
  double point_refine_above = 0.95;
  std::filesystem::path cache_dir;  ///< decomposition cache; empty: none
  std::filesystem::path mjcf_file;  ///< also write the model here when non-empty
  double max_step = 0.005;          ///< densify: translation between checked poses (0: as given)
  double max_rotation = 0.005;      ///< densify: rotation between checked poses (rad)
  double tolerance = 0.005;         ///< two checkers disagree when they differ by more than this
  double near = 0.02;               ///< values above are "clear" and compare equal (<= margin)
  int threads = 0;                  ///< 0: all cores
  /// The path's end must be the problem's goal pose ("pose") or pass Assemble-Them-All's test
  /// ("disassembled", planner/search/disassembly_test.h; the dynamic run then aims at the path's
  /// end), or "none": the motion alone is judged and where the path begins and ends against the
  /// problem's start and goal is a warning (a path planned for another goal, such as OMPL.app's
  /// shipped Twistycool path).
  std::string goal_test = "pose";
  /// Strict mode: also certify the path's poses and motions with FCL on the raw meshes
  /// (planner/postprocess/path_certifier.h, the same function `cmg plan --strict` calls); any
  /// contact fails.
  bool strict = false;
  CertifierConfig certify;  ///< threads: `threads`
};

/// One checked pose. sdf/fcl/mujoco are signed clearances (negative: penetration depth).
struct PoseCheck {
  int index = 0;
  int source_index = -1;  ///< line of the path file, -1 for poses added by densification
  Pose pose;              ///< normalized
  double sdf = 0.0;
  double fcl = 0.0;
  bool fcl_overlap = false;
  double mujoco = 0.0;  ///< deepest contact, or +margin when none within the margin
  int contacts = 0;
  bool disagree = false;
  double dynamic_tracking = -1.0;   ///< dynamic: target-to-part translation error here
  double dynamic_min_dist = 1e300;  ///< dynamic: deepest contact since the previous pose
  Pose dynamic_deepest;             ///< dynamic: the part's pose at that contact (normalized)
  /// Exact point depth as a signed clearance (sim/point_depth.h); NaN where not examined.
  double point_depth = std::numeric_limits<double>::quiet_NaN();
  /// The same at dynamic_deepest, where the dynamic run's contact is beyond delta + bulge.
  double dynamic_point_depth = std::numeric_limits<double>::quiet_NaN();
};

/// The exact point depth (sim/point_depth.h) at every pose where some checker (SDF, FCL or MuJoCo)
/// reads deeper than `below` x delta. That is the quantity delta bounds, measured on the meshes:
/// a pose beyond delta fails the path, and a piece depth beyond delta + bulge fails it only if
/// its pose is (the pieces' separating translation can exceed every point's depth).
struct PointDepthReview {
  bool ran = false;
  int area_samples = 0;     ///< per part (plus every vertex)
  double below = 0.0;       ///< examined: some checker deeper than below x delta
  int examined = 0;         ///< poses measured
  int piece_flagged = 0;    ///< poses whose piece depth exceeds delta + bulge (all examined)
  int beyond_delta = 0;     ///< examined poses whose deepest point is deeper than delta
  int confirmed_pose = -1;  ///< the piece-flagged pose with the deepest piece depth beyond delta
  int worst_pose = -1;      ///< lowest point-depth clearance among the examined
  double worst_clearance = std::numeric_limits<double>::infinity();
  /// Dynamic run: the intervals whose deepest contact is beyond delta + bulge, each measured at
  /// the part's pose there; the penetration fails the path only if one is deeper than delta.
  int dynamic_flagged = 0;
  int dynamic_beyond_delta = 0;
  int dynamic_worst_pose = -1;  ///< the pose whose interval it is
  double dynamic_worst_clearance = std::numeric_limits<double>::infinity();
  /// Interpolants between checked poses (ReplayConfig::point_refine_steps): the motions next to
  /// the examined poses deeper than refine_above x delta, each measured at steps - 1 points.
  int refine_steps = 0;
  double refine_above = 0.0;
  int refined_motions = 0;
  int refined_poses = 0;
  int refined_beyond_delta = 0;
  int refined_worst_after = -1;  ///< the deepest interpolant lies after this pose...
  double refined_worst_t = 0.0;  ///< ...at this fraction of the motion to the next
  double refined_worst_clearance = std::numeric_limits<double>::infinity();
  std::size_t points = 0;  ///< surface points per pose (both parts)
  double seconds = 0.0;
};

/// Agreement of two checkers over the poses where either is below `near`.
struct Agreement {
  std::string a, b;
  int compared = 0;
  int disagreements = 0;
  double mean_abs = 0.0, max_abs = 0.0, bias = 0.0;  ///< of a - b (clamped at near)
};

struct DynamicResult {
  bool ran = false;
  bool reached_goal = false;
  bool stuck = false;
  int stuck_pose = -1;  ///< index into poses where the part fell behind
  Pose final_pose;      ///< normalized
  double final_translation_error = 0.0, final_rotation_error = 0.0;
  double max_tracking_translation = 0.0, max_tracking_rotation = 0.0;
  double max_penetration = 0.0;    ///< deepest contact during the run (positive depth)
  double max_contact_force = 0.0;  ///< largest normal force of one contact (N, mass 1)
  long steps = 0;
  double sim_time = 0.0, seconds = 0.0;
  int contact_overflows = 0;  ///< steps whose contact buffer or constraint rows overflowed (0)
  /// Steps redone with a larger model (contact buffer or constraint rows grown to what the
  /// step needed) and the final sizes.
  int capacity_rebuilds = 0;
  int nconmax = 0, njmax = 0;
  int most_contacts = 0;         ///< largest contact count of one step
  int most_constraint_rows = 0;  ///< largest constraint row count of one step
  bool interrupted = false;      ///< stopped by the interrupt flag at sim_time (the rest not run)
  /// MuJoCo found the state unstable (bad qpos / qvel / qacc) and reset it, at sim_time: the run
  /// stops there (the reset put the clock back to 0, so it never ended).
  bool diverged = false;
};

/// MuJoCo's contact buffer in the kinematic checks: poses whose contacts overflowed the first
/// model's buffer are checked again with a model that holds them all.
struct ContactCapacity {
  int initial_nconmax = 0;  ///< the first model's buffer (MjcfScene::nconmax is the last one)
  int rebuilds = 0;         ///< larger models made
  int rechecked_poses = 0;  ///< poses checked again (counted once per model)
  long most_contacts = 0;   ///< largest contact count of one pose
};

/// Largest MuJoCo contact buffer a replay makes (mjContact is 528 bytes in 2.2.2: 5.3 GB per
/// mjData); a pose with more contacts stops the replay with a SimError instead of a verdict.
inline constexpr long kMaxContactBuffer = 10'000'000;
/// Largest mjData the dynamic run makes when its constraint rows grow (MuJoCo 2.2.2 allocates
/// about 52 njmax^2 bytes: its dense constraint matrices and a stack sized with them).
inline constexpr double kMaxDynamicDataBytes = 2.0 * 1024 * 1024 * 1024;

struct ReplayReport {
  /// "pass" or "fail"; "interrupted" when the interrupt flag stopped the checks (no verdict:
  /// `poses` then holds only the poses the three checkers finished, the point review only the
  /// poses it measured, and nothing is judged).
  std::string verdict;
  std::vector<std::string> failures;  ///< why it failed, one line each
  std::vector<std::string> warnings;
  std::vector<PoseCheck> poses;
  int path_poses = 0;  ///< poses in the path file
  double delta = 0.0, scale = 1.0;
  double allowance_pieces = 0.0;  ///< delta + both parts' bulge: limit for piece-based depths
  double max_penetration_sdf = 0.0, max_penetration_fcl = 0.0, max_penetration_mujoco = 0.0;
  std::vector<Agreement> agreement;
  PointDepthReview point_review;
  int disagreements = 0;  ///< poses where some pair of checkers disagrees
  PartFidelity static_fidelity, moving_fidelity;
  MjcfScene scene;  ///< xml cleared after use; counts kept (nconmax: the last model's)
  ContactCapacity capacity;
  std::string narrowphase;  ///< MuJoCo mesh-mesh collision used ("epa" or "mpr")
  DynamicResult dynamic;
  double kinematic_seconds = 0.0, decomposition_seconds = 0.0, model_seconds = 0.0;
  double sdf_seconds = 0.0, mujoco_seconds = 0.0, fcl_seconds = 0.0;  ///< CPU, all threads
  bool strict = false;              ///< the certificate below ran and is part of the verdict
  CertificationReport certificate;  ///< strict mode: the path file's poses and motions
  nlohmann::json problem;           ///< name, file
};

/// Replays `path` (poses of the moving mesh frame in input units, as in a .path file).
/// Throws InputError for an empty path, SimError when MuJoCo fails. `interrupt` (may be null)
/// stops the checks cleanly when set (Ctrl-C): the report says "interrupted" and keeps what was
/// checked. A problem whose grid builds were interrupted (PreparedProblem::interrupted) gives an
/// "interrupted" report with no pose checked.
ReplayReport replay_path(const PreparedProblem& problem, const Path& path,
                         const ReplayConfig& config, const std::atomic<bool>* interrupt = nullptr);

/// The normalized poses that get checked (densified per config) and each one's source line.
std::vector<PoseCheck> poses_to_check(const PreparedProblem& problem, const Path& path,
                                      const ReplayConfig& config);

/// When the dynamic run's target reaches each of `poses` (s): each motion at most `speed` and
/// `angular_speed`, and at least one time step `dt`.
std::vector<double> dynamic_arrival_times(const std::vector<PoseCheck>& poses,
                                          const DynamicConfig& config, double dt);
/// The most time steps a dynamic run may take; more is refused before any check (InputError).
inline constexpr double kMaxDynamicSteps = 1e7;

/// Runs the dynamic replay over `poses` (normalized), filling their dynamic fields. `interrupt`
/// (may be null) stops it within a few hundred steps (DynamicResult::interrupted).
DynamicResult run_dynamic(const std::string& xml, std::vector<PoseCheck>& poses, const Pose& goal,
                          const DynamicConfig& config,
                          const std::atomic<bool>* interrupt = nullptr);

nlohmann::json to_json(const ReplayReport& report);
/// A few lines for a terminal.
std::string summary(const ReplayReport& report);

/// SetupConfig from a sidecar's "setup" object (docs/formats.md); missing keys keep defaults.
/// Throws InputError naming the key for a wrong type.
SetupConfig setup_from_json(const nlohmann::json& setup);

}  // namespace cmg::sim
