// Path sampling, the fixed camera, panel choice, the panels' cameras and the frame strip.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "models/error.h"
#include "planner/geometry/configuration.h"
#include "render/render.h"
#include "render/scene_renderer.h"

namespace cmg {

namespace {

double moving_radius(const PreparedProblem& p) {
  double r = 0;
  for (const auto& v : p.normalized.moving_part.vertices) r = std::max(r, v.norm());
  return r;
}

bool same_pose(const Pose& a, const Pose& b) {
  return a.position == b.position && a.orientation.coeffs() == b.orientation.coeffs();
}

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

}  // namespace

std::vector<PathSample> sample_path(const PreparedProblem& p, const Path& path, double max_step,
                                    double max_rotation, bool evaluate) {
  if (path.poses.empty()) throw InputError("render: the path has no poses");
  const Normalization& norm = p.normalized.normalization;
  const Path dense =
      max_step > 0 ? densify(path, norm.to_input_length(max_step), max_rotation) : path;
  const double radius = moving_radius(p);
  std::vector<PathSample> out(dense.poses.size());
  std::vector<double> length(out.size(), 0.0);
  std::vector<std::size_t> originals;  // dense index of each file pose
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].pose = norm.to_normalized(dense.poses[i]);
    if (i > 0)
      length[i] = length[i - 1] + (out[i].pose.position - out[i - 1].pose.position).norm() +
                  radius * out[i].pose.orientation.angularDistance(out[i - 1].pose.orientation);
    if (originals.size() < path.poses.size() &&
        same_pose(dense.poses[i], path.poses[originals.size()]))
      originals.push_back(i);
  }
  if (originals.size() != path.poses.size()) throw std::logic_error("densify lost a pose");
  for (std::size_t j = 0; j + 1 < originals.size(); ++j) {
    const std::size_t a = originals[j], b = originals[j + 1];
    const double span = length[b] - length[a];
    for (std::size_t i = a; i < b; ++i)
      out[i].source_index = j + (span > 0 ? (length[i] - length[a]) / span : 0.0);
  }
  out.back().source_index = static_cast<double>(path.poses.size() - 1);
  const double total = length.back();
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i].fraction = total > 0 ? length[i] / total : 0.0;
  if (evaluate) {
#pragma omp parallel
    {
      std::vector<Contact> contacts;
#pragma omp for schedule(dynamic, 16)
      for (std::size_t i = 0; i < out.size(); ++i) {
        out[i].contacts = p.oracle->contacts(pose_to_config(out[i].pose), contacts);
        out[i].clearance = p.oracle->combined_clearance(out[i].pose.isometry());
      }
    }
  }
  return out;
}

RenderCamera path_camera(const PreparedProblem& p, const std::vector<PathSample>& samples,
                         const RenderConfig& config) {
  const auto& n = p.normalized;
  std::vector<std::pair<Eigen::Vector3d, double>> balls;  // centre, radius
  for (const auto& v : n.static_part.vertices) balls.emplace_back(v, 0.0);
  if (config.framing == Framing::assembly || samples.empty()) {
    const Eigen::Isometry3d start = n.start.isometry();
    for (const auto& v : n.moving_part.vertices) balls.emplace_back(start * v, 0.0);
  } else {
    const double r = moving_radius(p);
    for (const auto& s : samples) balls.emplace_back(s.pose.position, r);
  }
  Eigen::AlignedBox3d box;
  for (const auto& [c, r] : balls) {
    box.extend(c + Eigen::Vector3d::Constant(r));
    box.extend(c - Eigen::Vector3d::Constant(r));
  }
  const Eigen::Vector3d centre = box.center();
  double radius = 1e-6;
  for (const auto& [c, r] : balls) radius = std::max(radius, (c - centre).norm() + r);
  return frame_camera(centre, radius, config);
}

std::vector<StripPanel> choose_panels(const std::vector<PathSample>& samples, int panels,
                                      double tight_gap, double input_scale) {
  if (samples.empty() || panels < 1) return {};
  std::vector<std::size_t> chosen = {0};
  std::vector<PanelKind> kinds = {PanelKind::start};
  if (panels >= 2) {
    chosen.push_back(samples.size() - 1);
    kinds.push_back(PanelKind::goal);
  }
  auto gap_to_chosen = [&](std::size_t i) {
    double g = 2.0;
    for (std::size_t c : chosen)
      g = std::min(g, std::abs(samples[i].fraction - samples[c].fraction));
    return g;
  };
  auto is_tight = [&](std::size_t i) {
    return samples[i].contacts > 0 || samples[i].clearance < tight_gap;
  };
  // Tight poses, best first.
  std::vector<std::size_t> tight;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (is_tight(i)) tight.push_back(i);
  std::stable_sort(tight.begin(), tight.end(), [&](std::size_t a, std::size_t b) {
    if (samples[a].contacts != samples[b].contacts)
      return samples[a].contacts > samples[b].contacts;
    return samples[a].clearance < samples[b].clearance;
  });
  const int rest = panels - static_cast<int>(chosen.size());
  const int tight_budget = (rest + 1) / 2;
  const double min_gap = 0.5 / std::max(1, panels - 1);
  int taken = 0;
  for (std::size_t i : tight) {
    if (taken == tight_budget) break;
    if (gap_to_chosen(i) < min_gap) continue;
    chosen.push_back(i);
    kinds.push_back(PanelKind::tight);
    ++taken;
  }
  // Fill the largest gaps along the path, with the free moves between the passages: the free
  // pose nearest the gap's middle if one is in its middle half, else the pose at the middle.
  while (static_cast<int>(chosen.size()) < panels) {
    std::size_t middle = 0;
    double half_gap = -1;
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (const double g = gap_to_chosen(i); g > half_gap) {
        half_gap = g;
        middle = i;
      }
    std::size_t best = middle;
    double best_offset = 0.5 * half_gap;  // within the gap's middle half
    for (std::size_t i = 0; i < samples.size() && is_tight(middle); ++i) {
      const double offset = std::abs(samples[i].fraction - samples[middle].fraction);
      if (!is_tight(i) && offset <= best_offset) {
        best_offset = offset;
        best = i;
      }
    }
    chosen.push_back(best);
    kinds.push_back(PanelKind::spread);
  }
  std::vector<StripPanel> out;
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    StripPanel panel;
    panel.sample = samples[chosen[k]];
    panel.kind = kinds[k];
    out.push_back(panel);
  }
  std::stable_sort(out.begin(), out.end(), [](const StripPanel& a, const StripPanel& b) {
    return a.sample.fraction < b.sample.fraction;
  });
  for (StripPanel& panel : out) {
    const PathSample& s = panel.sample;
    const char* kind = panel.kind == PanelKind::start   ? "START  "
                       : panel.kind == PanelKind::goal  ? "GOAL  "
                       : panel.kind == PanelKind::tight ? "TIGHT  "
                                                        : "";
    const bool whole = std::abs(s.source_index - std::round(s.source_index)) < 1e-9;
    panel.label = kind + format("s=%.2f", s.fraction) + "\n" +
                  format(whole ? "pose %.0f" : "pose %.1f", s.source_index) + "  " +
                  (s.contacts > 0 ? std::to_string(s.contacts) + " contacts"
                                  : format("gap %.3g", s.clearance / input_scale));
  }
  return out;
}

std::vector<RenderCamera> panel_cameras(const PreparedProblem& p,
                                        const std::vector<PathSample>& samples,
                                        const std::vector<StripPanel>& panels,
                                        const RenderConfig& config) {
  if (config.camera == CameraMode::fixed)
    return std::vector<RenderCamera>(panels.size(), path_camera(p, samples, config));
  // The parts stay below the labels' box (two lines, drawn at the top left).
  const int scale = label_scale(config.height);
  const CameraFit fit(config, config.labels ? text_size("0\n0", scale)[1] + 6 * scale : 0);
  const ViewBounds fixed_part = fit.bounds(p.normalized.static_part.vertices);
  std::vector<RenderCamera> out;
  for (const StripPanel& panel : panels) {
    ViewBounds parts = fixed_part;
    parts.merge(fit.bounds(p.normalized.moving_part.vertices, panel.sample.pose.isometry()));
    out.push_back(fit.camera(parts));
  }
  return out;
}

StripResult render_strip(const PreparedProblem& p, const Path& path, const RenderConfig& config,
                         const std::filesystem::path& file) {
  const auto t0 = std::chrono::steady_clock::now();
  validate(config);
  const auto samples = sample_path(p, path, config.strip_step, 0.02, true);
  const double gap = config.tight_gap > 0 ? config.tight_gap : 3.0 * p.oracle->config().delta;
  StripResult result;
  result.panels = choose_panels(samples, config.panels, gap, p.normalized.normalization.scale);
  const auto cameras = panel_cameras(p, samples, result.panels, config);
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    result.panels[k].camera = cameras[k];
    result.panels[k].fill = parts_fill(cameras[k], p.normalized.static_part,
                                       p.normalized.moving_part, result.panels[k].sample.pose);
  }
  SceneRenderer renderer(p.normalized.static_part, p.normalized.moving_part, cameras.front(),
                         config);

  const int n = static_cast<int>(result.panels.size());
  const int columns = config.columns > 0 ? std::min(config.columns, n) : n;
  const int rows = (n + columns - 1) / columns;
  const int w = config.width, h = config.height;
  result.image = RgbImage(columns * w, rows * h, {255, 255, 255});
  RgbImage frame;
  std::vector<Contact> contacts;
  const int scale = label_scale(h);
  for (int k = 0; k < n; ++k) {
    const StripPanel& panel = result.panels[k];
    std::vector<Eigen::Vector3f> markers;
    if (config.show_contacts) {
      p.oracle->contacts(pose_to_config(panel.sample.pose), contacts);
      for (const Contact& c : contacts) markers.push_back(c.point);
    }
    renderer.set_camera(panel.camera);
    renderer.render(panel.sample.pose, frame, markers);
    if (config.labels) {
      const auto size = text_size(panel.label, scale);
      fill_rect(frame, 0, 0, size[0] + 8 * scale, size[1] + 6 * scale, {20, 24, 32}, 0.72);
      draw_text(frame, 4 * scale, 3 * scale, panel.label, {255, 255, 255}, scale);
    }
    const int x = (k % columns) * w, y = (k / columns) * h;
    blit(frame, result.image, x, y);
    if (k % columns) fill_rect(result.image, x, y, std::max(1, scale), h, {60, 64, 72});
    if (k >= columns) fill_rect(result.image, x, y, w, std::max(1, scale), {60, 64, 72});
  }
  if (!file.empty()) write_png(result.image, file, config.png_level);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace cmg
