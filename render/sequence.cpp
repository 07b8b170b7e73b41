// Image sequences (parallel PNG encoding) and MP4 video through ffmpeg.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <mutex>
#include <regex>
#include <thread>

#include "models/error.h"
#include "planner/geometry/configuration.h"
#include "render/render.h"
#include "render/scene_renderer.h"

namespace cmg {

namespace {

using clock_type = std::chrono::steady_clock;

double since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Frames waiting for an encoder; bounded so the renderer cannot run far ahead.
class FrameQueue {
 public:
  explicit FrameQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(std::size_t index, RgbImage&& image) {
    std::unique_lock<std::mutex> lock(mutex_);
    space_.wait(lock, [&] { return items_.size() < capacity_ || closed_; });
    if (closed_) return;
    items_.emplace_back(index, std::move(image));
    ready_.notify_one();
  }
  bool pop(std::size_t& index, RgbImage& image) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return !items_.empty() || closed_; });
    if (items_.empty()) return false;
    index = items_.front().first;
    image = std::move(items_.front().second);
    items_.pop_front();
    space_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    ready_.notify_all();
    space_.notify_all();
  }

 private:
  std::size_t capacity_;
  std::deque<std::pair<std::size_t, RgbImage>> items_;
  bool closed_ = false;
  std::mutex mutex_;
  std::condition_variable ready_, space_;
};

// ffmpeg reading raw RGB frames on stdin, writing an MP4 to a temporary file that is renamed
// over the target on success.
class VideoPipe {
 public:
  VideoPipe(const std::filesystem::path& ffmpeg, const std::filesystem::path& file, int w, int h,
            double fps)
      : file_(file) {
    if (!file.parent_path().empty()) std::filesystem::create_directories(file.parent_path());
    std::string temp_name = file.filename().string();
    temp_name.insert(0, 1, '.');
    temp_name += ".tmp" + std::to_string(::getpid()) + ".mp4";
    temp_ = file.parent_path() / temp_name;
    char rate[32];
    std::snprintf(rate, sizeof rate, "%.6g", fps);
    const std::string cmd =
        shell_quote(ffmpeg.string()) + " -hide_banner -loglevel error -y -f rawvideo" +
        " -pix_fmt rgb24 -s " + std::to_string(w) + "x" + std::to_string(h) + " -r " + rate +
        " -i - -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -preset veryfast -crf 20" +
        " -pix_fmt yuv420p -movflags +faststart -f mp4 " + shell_quote(temp_.string());
    old_sigpipe_ = std::signal(SIGPIPE, SIG_IGN);
    pipe_ = ::popen(cmd.c_str(), "w");
    if (!pipe_) {
      std::signal(SIGPIPE, old_sigpipe_);
      throw std::runtime_error("cannot start ffmpeg");
    }
  }
  ~VideoPipe() {
    if (pipe_) ::pclose(pipe_);
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
    std::signal(SIGPIPE, old_sigpipe_);
  }
  void write(const RgbImage& image) {
    if (ok_ &&
        std::fwrite(image.pixels.data(), 1, image.pixels.size(), pipe_) != image.pixels.size())
      ok_ = false;
  }
  /// Waits for ffmpeg; returns an empty string on success, else what went wrong.
  std::string finish() {
    const int status = ::pclose(pipe_);
    pipe_ = nullptr;
    if (!ok_ || status != 0)
      return "ffmpeg failed (exit status " + std::to_string(status) + ") writing " + file_.string();
    std::filesystem::rename(temp_, file_);
    return "";
  }

 private:
  std::filesystem::path file_, temp_;
  FILE* pipe_ = nullptr;
  bool ok_ = true;
  void (*old_sigpipe_)(int) = SIG_DFL;
};

// Deletes <prefix><digits>.png files numbered `from` and above (left by a longer earlier run).
void remove_stale_frames(const std::filesystem::path& dir, const std::string& prefix,
                         std::size_t from) {
  const std::regex re(std::regex_replace(prefix, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)") +
                      R"((\d+)\.png)");
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, re) && std::stoull(m[1]) >= from)
      std::filesystem::remove(entry.path(), ec);
  }
}

}  // namespace

std::optional<std::filesystem::path> find_ffmpeg() {
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  std::string all = path;
  std::size_t begin = 0;
  while (begin <= all.size()) {
    const std::size_t end = std::min(all.find(':', begin), all.size());
    const std::filesystem::path candidate =
        std::filesystem::path(all.substr(begin, end - begin)) / "ffmpeg";
    if (end > begin && ::access(candidate.c_str(), X_OK) == 0) return candidate;
    begin = end + 1;
  }
  return std::nullopt;
}

std::vector<RenderCamera> sequence_cameras(const PreparedProblem& p,
                                           const std::vector<PathSample>& samples,
                                           const std::vector<std::size_t>& frames,
                                           const RenderConfig& config, const SequenceConfig& seq) {
  if (config.camera == CameraMode::fixed)
    return std::vector<RenderCamera>(frames.size(), path_camera(p, samples, config));
  // The parts stay above the s= caption at the bottom.
  const CameraFit fit(config, 0, config.labels ? 10 * label_scale(config.height) : 0);
  std::vector<Pose> poses;
  for (std::size_t i : frames) poses.push_back(samples[i].pose);
  const int window = static_cast<int>(std::lround(seq.follow_seconds * seq.fps));
  return follow_cameras(fit, fit.bounds(p.normalized.static_part.vertices),
                        p.normalized.moving_part, poses, window);
}

SequenceResult render_sequence(const PreparedProblem& p, const Path& path,
                               const RenderConfig& config, const SequenceConfig& seq,
                               const std::atomic<bool>* interrupt) {
  const auto t0 = clock_type::now();
  validate(config);
  if (seq.every < 1)
    throw InputError("render: --every must be >= 1, got " + std::to_string(seq.every));
  if (!(seq.step >= 0 && seq.step < 1)) throw InputError("render: --step must be in [0, 1)");
  // ffmpeg reads the rate as written (%.6g): 1e-20 failed to parse after every frame was rendered.
  if (!(seq.fps >= 0.01 && seq.fps <= 240))
    throw InputError("render: --fps must be in [0.01, 240]");
  if (!(seq.follow_seconds >= 0 && seq.follow_seconds <= 60))
    throw InputError("render: --follow-window must be in [0, 60] seconds");
  SequenceResult result;
  std::optional<std::filesystem::path> ffmpeg;
  if (!seq.video.empty()) {
    ffmpeg = find_ffmpeg();
    if (!ffmpeg)
      result.video_message =
          "ffmpeg is not installed (not found on PATH), so no video was written to " +
          seq.video.string() + "; install it with scripts/install-deps.sh or " +
          "apt-get install ffmpeg" +
          (seq.dir.empty() ? "" : "; the PNG frames are in " + seq.dir.string());
  }
  if (seq.dir.empty() && !ffmpeg) return result;

  const auto samples = sample_path(p, path, seq.step, seq.max_rotation, false);
  std::vector<std::size_t> picks;
  for (std::size_t i = 0; i < samples.size(); i += seq.every) picks.push_back(i);
  if (picks.back() != samples.size() - 1) picks.push_back(samples.size() - 1);
  const std::vector<RenderCamera> cameras = sequence_cameras(p, samples, picks, config, seq);
  SceneRenderer renderer(p.normalized.static_part, p.normalized.moving_part, cameras.front(),
                         config);
  std::unique_ptr<VideoPipe> video;
  if (ffmpeg)
    video = std::make_unique<VideoPipe>(*ffmpeg, seq.video, config.width, config.height, seq.fps);

  // Encoders.
  const int threads = config.encode_threads > 0
                          ? config.encode_threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  result.encode_threads = seq.dir.empty() ? 0 : threads;
  if (!seq.dir.empty()) {
    std::filesystem::create_directories(seq.dir);
    for (std::size_t k = 0; k < picks.size(); ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%05zu.png", k);
      result.files.push_back(seq.dir / (seq.prefix + name));
    }
  }
  FrameQueue queue(2 * static_cast<std::size_t>(threads));
  std::mutex error_mutex;
  std::exception_ptr error;
  std::atomic<std::int64_t> encode_ns{0};
  std::vector<std::thread> workers;
  for (int t = 0; t < result.encode_threads; ++t)
    workers.emplace_back([&] {
      std::size_t index;
      RgbImage image;
      while (queue.pop(index, image)) {
        const auto te = clock_type::now();
        try {
          write_png(image, result.files[index], config.png_level);
        } catch (...) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!error) error = std::current_exception();
          queue.close();
        }
        encode_ns +=
            std::chrono::duration_cast<std::chrono::nanoseconds>(clock_type::now() - te).count();
      }
    });

  // Render on this thread (the one GL context).
  const int scale = label_scale(config.height);
  std::vector<Contact> contacts;
  result.planned_frames = picks.size();
  std::size_t rendered = 0;
  try {
    for (std::size_t k = 0; k < picks.size(); ++k) {
      if (interrupt && interrupt->load()) {
        result.interrupted = true;
        break;
      }
      const PathSample& s = samples[picks[k]];
      std::vector<Eigen::Vector3f> markers;
      if (config.show_contacts) {
        p.oracle->contacts(pose_to_config(s.pose), contacts);
        for (const Contact& c : contacts) markers.push_back(c.point);
      }
      const auto tr = clock_type::now();
      RgbImage frame;
      renderer.set_camera(cameras[k]);
      renderer.render(s.pose, frame, markers);
      result.render_seconds += since(tr);
      if (config.labels) {
        char label[64];
        std::snprintf(label, sizeof label, "s=%.2f", s.fraction);
        draw_text(frame, 4 * scale, config.height - 10 * scale, label, {40, 44, 52}, scale);
      }
      const FrameFill fill =
          parts_fill(cameras[k], p.normalized.static_part, p.normalized.moving_part, s.pose);
      result.least_fill.span = k ? std::min(result.least_fill.span, fill.span) : fill.span;
      result.least_fill.area = k ? std::min(result.least_fill.area, fill.area) : fill.area;
      result.mean_fill.span += fill.span;
      result.mean_fill.area += fill.area;
      if (video) video->write(frame);
      if (!seq.dir.empty()) queue.push(k, std::move(frame));
      rendered = k + 1;
    }
  } catch (...) {
    queue.close();
    for (auto& w : workers) w.join();
    throw;
  }
  queue.close();
  for (auto& w : workers) w.join();
  if (error) std::rethrow_exception(error);
  result.encode_seconds = encode_ns.load() * 1e-9;
  result.frames = rendered;
  if (rendered) {
    result.mean_fill.span /= rendered;
    result.mean_fill.area /= rendered;
  }
  result.files.resize(seq.dir.empty() ? 0 : rendered);
  if (!seq.dir.empty()) remove_stale_frames(seq.dir, seq.prefix, rendered);
  if (video && result.interrupted) {
    result.video_message = "interrupted: no video was written to " + seq.video.string();
  } else if (video) {
    result.video_message = video->finish();
    result.video_written = result.video_message.empty();
  }
  result.wall_seconds = since(t0);
  return result;
}

}  // namespace cmg
