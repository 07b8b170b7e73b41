#pragma once
// Off-screen rendering of the two parts with MuJoCo's renderer in an OSMesa context (no display,
// no GPU). The GL context is created once per process and shared; a SceneRenderer owns one
// visual-only MuJoCo model (two mesh geoms, no collisions, the moving part on a mocap body).
// Render calls are serialized by a process-wide lock, so renderers may be used from any thread.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "models/mesh.h"
#include "models/pose.h"
#include "render/image.h"
#include "render/render_config.h"

namespace cmg {

class SceneRenderer {
 public:
  /// `static_part` in the world frame, `moving_part` in its own frame (both normalized, as in
  /// NormalizedProblem). Throws std::runtime_error when MuJoCo or OSMesa fails.
  SceneRenderer(const Mesh& static_part, const Mesh& moving_part, const RenderCamera& camera,
                const RenderConfig& config);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// Renders the moving part at `moving_pose` (its frame -> world) into `out` (resized to the
  /// camera's size), with optional red marker dots at world points.
  void render(const Pose& moving_pose, RgbImage& out,
              const std::vector<Eigen::Vector3f>& markers = {});

  /// Renders the next frames from `camera` (same frame size): per-panel and following cameras.
  void set_camera(const RenderCamera& camera);
  const RenderCamera& camera() const { return camera_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RenderCamera camera_;
};

/// The MJCF text SceneRenderer loads (meshes inline, split along creases); exposed for tests
/// and debugging.
std::string scene_mjcf(const Mesh& static_part, const Mesh& moving_part, const RenderCamera& camera,
                       const RenderConfig& config);

}  // namespace cmg
