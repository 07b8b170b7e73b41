#pragma once
// Pictures of a motion: a frame strip (start, tight passages, free moves, goal side by side in
// one PNG) and image sequences / MP4 videos. Paths are in the input's units and frame (as read
// from a .path file); everything is rendered in the problem's normalized frame, by default with
// cameras framed on the parts (render/framing.h), all looking the same way.
#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "models/path.h"
#include "planner/geometry/problem_setup.h"
#include "render/framing.h"
#include "render/image.h"
#include "render/render_config.h"

namespace cmg {

/// One pose of the densified path, with what the strip ranks it by.
struct PathSample {
  Pose pose;                 ///< moving part's centroid frame, normalized
  double source_index = 0;   ///< place in the file's poses: 3.5 = halfway from pose 3 to 4
  double fraction = 0;       ///< path length so far / total, in [0, 1]
  std::size_t contacts = 0;  ///< oracle contacts (|d| < delta); only when evaluated
  double clearance = 0;      ///< combined clearance, normalized units; only when evaluated
};

/// Densifies `path` (steps of at most `max_step` normalized units and `max_rotation` radians;
/// max_step 0 keeps the file's poses) and measures path length as centroid travel plus
/// rotation times the moving part's radius. With `evaluate`, fills contacts and clearance.
std::vector<PathSample> sample_path(const PreparedProblem& problem, const Path& path,
                                    double max_step, double max_rotation, bool evaluate);

/// The fixed camera (CameraMode::fixed) every frame of `samples` is rendered with
/// (RenderConfig::framing).
RenderCamera path_camera(const PreparedProblem& problem, const std::vector<PathSample>& samples,
                         const RenderConfig& config);

enum class PanelKind { start, goal, tight, spread };

struct StripPanel {
  PathSample sample;
  PanelKind kind = PanelKind::spread;
  std::string label;
  RenderCamera camera;  ///< what the panel was rendered from (render_strip)
  FrameFill fill;       ///< how much of the panel the parts take (render_strip)
};

/// Picks `panels` samples in path order: the start, the goal, up to half of the rest at the
/// tightest poses (most contacts, then least clearance, among those with contacts or clearance
/// below `tight_gap`), kept apart along the path, and the rest spread to fill the largest gaps
/// in path length. Samples must be evaluated.
std::vector<StripPanel> choose_panels(const std::vector<PathSample>& samples, int panels,
                                      double tight_gap, double input_scale);

struct StripResult {
  RgbImage image;                  ///< columns*width x rows*height
  std::vector<StripPanel> panels;  ///< each with its camera
  double seconds = 0;
};

/// The camera of each panel: with CameraMode::follow framed on the static part and the moving
/// part at the panel's pose (same view direction for all), else path_camera.
std::vector<RenderCamera> panel_cameras(const PreparedProblem& problem,
                                        const std::vector<PathSample>& samples,
                                        const std::vector<StripPanel>& panels,
                                        const RenderConfig& config);

/// Renders the strip and, when `file` is not empty, writes it as PNG (atomically).
StripResult render_strip(const PreparedProblem& problem, const Path& path,
                         const RenderConfig& config, const std::filesystem::path& file);

struct SequenceConfig {
  std::filesystem::path dir;    ///< numbered PNGs <prefix>00000.png...; empty = none
  std::filesystem::path video;  ///< MP4 through ffmpeg; empty = none
  int every = 1;                ///< every k-th pose of the densified path (the last is always in)
  double step = 0.01;           ///< densify step, normalized units (0 = the file's poses)
  double max_rotation = 0.02;   ///< densify rotation step, radians
  double fps = 30;
  /// Following camera (CameraMode::follow): frames the parts over this many seconds of video
  /// (at `fps`) either side of each frame.
  double follow_seconds = 1.0;
  std::string prefix = "frame_";
};

struct SequenceResult {
  std::size_t frames = 0;
  std::vector<std::filesystem::path> files;
  double render_seconds = 0;  ///< GL render + read-back, summed
  double encode_seconds = 0;  ///< PNG encode + write, summed over encoder threads
  double wall_seconds = 0;    ///< the whole call
  int encode_threads = 0;
  bool video_written = false;
  std::string video_message;  ///< why no video was written (e.g. ffmpeg not installed)
  /// Stopped by the interrupt flag: `frames` (and the first `frames` files) were written, the
  /// rest and the video were not.
  bool interrupted = false;
  std::size_t planned_frames = 0;  ///< frames the whole sequence has
  FrameFill least_fill;  ///< the smallest span and area the parts take over the frames written
  FrameFill mean_fill;   ///< their means
};

/// The camera of each frame (the poses of the densified path a sequence shows): with
/// CameraMode::follow a camera following the parts (follow_cameras over
/// round(follow_seconds * fps) frames either side), else path_camera for every frame.
std::vector<RenderCamera> sequence_cameras(const PreparedProblem& problem,
                                           const std::vector<PathSample>& samples,
                                           const std::vector<std::size_t>& frames,
                                           const RenderConfig& config,
                                           const SequenceConfig& sequence);

/// Renders every k-th pose; PNGs are encoded and written by parallel threads while the single
/// GL context renders the next frames; frames go to ffmpeg's stdin for the video. `interrupt`
/// (may be null) stops it cleanly between frames (SequenceResult::interrupted).
SequenceResult render_sequence(const PreparedProblem& problem, const Path& path,
                               const RenderConfig& config, const SequenceConfig& sequence,
                               const std::atomic<bool>* interrupt = nullptr);

/// ffmpeg on PATH, if any.
std::optional<std::filesystem::path> find_ffmpeg();

}  // namespace cmg
