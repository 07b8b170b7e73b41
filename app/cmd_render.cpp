// `cmg render`: pictures of a path file's motion: a frame strip PNG, a numbered PNG sequence
// and/or an MP4 (ffmpeg). The problem and the oracle settings come from the path's sidecar.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/options.h"
#include "models/atomic_file.h"
#include "models/error.h"
#include "models/path.h"
#include "models/problem.h"
#include "render/render.h"

namespace cmg::app {
namespace {

struct RenderOptions {
  std::string path_file;
  std::string problem_file;
  std::string strip;
  std::string size = "640x480";
  std::string camera = "follow";
  std::string framing = "path";
  std::string static_colour = "#8ca1bf";
  std::string moving_colour = "#f2801f";
  double static_alpha = 1.0;
  bool no_shadows = false;
  bool no_labels = false;
  SequenceConfig sequence;
  std::string sequence_dir, video;
  RenderConfig config;
  SetupOptions setup;
  CLI::App* app = nullptr;
};

// The resolved configuration of a run, written next to its output (docs/render.md).
nlohmann::json render_json(const RenderOptions& o, const RenderConfig& c,
                           const std::filesystem::path& problem_file) {
  const auto colour = [](const auto& rgba) { return std::vector<float>(rgba.begin(), rgba.end()); };
  return {{"format", "cmg-render-1"},
          {"path_file", std::filesystem::absolute(o.path_file).string()},
          {"problem_file", std::filesystem::absolute(problem_file).string()},
          {"outputs", {{"strip", o.strip}, {"sequence", o.sequence_dir}, {"video", o.video}}},
          {"view",
           {{"width", c.width},
            {"height", c.height},
            {"azimuth", c.azimuth},
            {"elevation", c.elevation},
            {"distance", c.distance},
            {"fovy", c.fovy},
            {"margin", c.margin},
            {"camera", c.camera == CameraMode::follow ? "follow" : "fixed"},
            {"framing", c.framing == Framing::path ? "path" : "assembly"},
            {"static_rgba", colour(c.static_rgba)},
            {"moving_rgba", colour(c.moving_rgba)},
            {"shadows", c.shadows},
            {"msaa", c.msaa},
            {"show_contacts", c.show_contacts},
            {"labels", c.labels},
            {"png_level", c.png_level}}},
          {"strip",
           {{"panels", c.panels},
            {"columns", c.columns},
            {"tight_gap", c.tight_gap},
            {"step", c.strip_step}}},
          {"sequence",
           {{"every", o.sequence.every},
            {"step", o.sequence.step},
            {"max_rotation", o.sequence.max_rotation},
            {"fps", o.sequence.fps},
            {"follow_seconds", o.sequence.follow_seconds},
            {"prefix", o.sequence.prefix}}}};
}

// Options of an output that is not asked for would change nothing: refused, as `plan` refuses
// the options its planner does not read.
void check_outputs_read(const RenderOptions& o) {
  const bool frames = !o.sequence_dir.empty() || !o.video.empty();
  for (const char* name : {"--every", "--step", "--encode-threads", "--follow-window"})
    if (!frames && o.app->count(name) > 0)
      throw InputError(std::string("render: ") + name +
                       " sets the image sequence or video: add --sequence DIR or --video FILE");
  if (o.video.empty() && o.app->count("--fps") > 0)
    throw InputError("render: --fps sets the video: add --video FILE");
  for (const char* name : {"--panels", "--columns", "--tight-gap"})
    if (o.strip.empty() && o.app->count(name) > 0)
      throw InputError(std::string("render: ") + name + " sets the strip: add --strip FILE");
}

int run_render(RenderOptions& o) {
  if (o.strip.empty() && o.sequence_dir.empty() && o.video.empty())
    throw InputError("render: nothing to write; give --strip FILE, --sequence DIR or --video FILE");
  check_outputs_read(o);
  RenderConfig& c = o.config;
  const auto size = parse_size(o.size);
  c.width = size[0];
  c.height = size[1];
  if (o.camera == "follow")
    c.camera = CameraMode::follow;
  else if (o.camera == "fixed")
    c.camera = CameraMode::fixed;
  else
    throw InputError("render: --camera must be 'follow' or 'fixed', got '" + o.camera + "'");
  if (c.camera == CameraMode::follow && o.app->count("--framing") > 0)
    throw InputError("render: --framing sets the fixed camera: add --camera fixed");
  if (c.camera == CameraMode::fixed && o.app->count("--follow-window") > 0)
    throw InputError("render: --follow-window sets the following camera, not --camera fixed");
  if (o.framing == "path")
    c.framing = Framing::path;
  else if (o.framing == "assembly")
    c.framing = Framing::assembly;
  else
    throw InputError("render: --framing must be 'path' or 'assembly', got '" + o.framing + "'");
  const auto sc = parse_colour(o.static_colour), mc = parse_colour(o.moving_colour);
  c.static_rgba = {sc[0], sc[1], sc[2], static_cast<float>(o.static_alpha)};
  c.moving_rgba = {mc[0], mc[1], mc[2], 1.0f};
  c.shadows = !o.no_shadows;
  c.labels = !o.no_labels;
  validate(c);

  const auto [sidecar, problem_file] = path_source(o.path_file, o.problem_file);
  apply_sidecar_setup(sidecar, *o.app, o.setup);
  const SetupConfig setup = resolve(o.setup);
  Problem problem = load_problem(problem_file);
  const Path path = read_path(o.path_file, sidecar_path_frame(sidecar, problem.path_frame));
  PreparedProblem p = prepare_problem(std::move(problem), setup);
  nlohmann::json record = render_json(o, c, problem_file);
  record["setup"] = to_json(setup);
  // Beside the output: <sequence folder>.json, else <strip>.json or <video>.json.
  auto beside = [](const std::string& output) {
    std::filesystem::path f = std::filesystem::path(output).lexically_normal();
    if (!f.has_filename()) f = f.parent_path();  // "frames/" -> "frames"
    return std::filesystem::path(f.string() + ".json");
  };
  const std::filesystem::path record_file = beside(!o.sequence_dir.empty() ? o.sequence_dir
                                                   : !o.strip.empty()      ? o.strip
                                                                           : o.video);
  warn_if_rescaled(sidecar, p.normalized.normalization);

  int code = kOk;
  if (!o.strip.empty()) {
    const StripResult r = render_strip(p, path, c, o.strip);
    std::printf("strip     %s: %zu panels, %dx%d, %.2f s\n", o.strip.c_str(), r.panels.size(),
                r.image.width, r.image.height, r.seconds);
    auto& fills = record["strip"]["fill"] = nlohmann::json::array();
    for (const auto& panel : r.panels) {
      std::string label = panel.label;
      for (char& ch : label)
        if (ch == '\n') ch = ' ';
      std::printf("  panel   %s  fill %.2f (area %.2f)\n", label.c_str(), panel.fill.span,
                  panel.fill.area);
      fills.push_back({{"span", panel.fill.span}, {"area", panel.fill.area}});
    }
    record["strip"]["seconds"] = r.seconds;
    record["strip"]["size"] = {r.image.width, r.image.height};
  }
  if (!o.sequence_dir.empty() || !o.video.empty()) {
    o.sequence.dir = o.sequence_dir;
    o.sequence.video = o.video;
    const InterruptScope interrupt;  // Ctrl-C: stop between frames, keep the ones written
    const SequenceResult r = render_sequence(p, path, c, o.sequence, interrupt.flag());
    if (r.frames)
      std::printf(
          "sequence  %zu frames%s%s, render %.1f ms/frame, encode %.1f ms/frame on %d "
          "threads, %.1f frames/s\n",
          r.frames, o.sequence_dir.empty() ? "" : " in ", o.sequence_dir.c_str(),
          1e3 * r.render_seconds / r.frames, 1e3 * r.encode_seconds / r.frames, r.encode_threads,
          r.frames / r.wall_seconds);
    if (r.frames)
      std::printf("fill      least %.2f (area %.2f), mean %.2f (area %.2f) of the frame\n",
                  r.least_fill.span, r.least_fill.area, r.mean_fill.span, r.mean_fill.area);
    if (r.video_written) std::printf("video     %s\n", o.video.c_str());
    auto& rs = record["sequence"];
    rs["frames"] = r.frames;
    rs["planned_frames"] = r.planned_frames;
    rs["interrupted"] = r.interrupted;
    rs["video_written"] = r.video_written;
    rs["video_message"] = r.video_message;
    rs["render_seconds"] = r.render_seconds;
    rs["encode_seconds"] = r.encode_seconds;
    rs["wall_seconds"] = r.wall_seconds;
    rs["fill"] = {{"least_span", r.least_fill.span},
                  {"least_area", r.least_fill.area},
                  {"mean_span", r.mean_fill.span},
                  {"mean_area", r.mean_fill.area}};
    if (r.interrupted) {
      const std::string where =
          o.sequence_dir.empty() ? "" : " (written to " + o.sequence_dir + ")";
      std::printf("sequence  INTERRUPTED after %zu of %zu frames%s; no video\n", r.frames,
                  r.planned_frames, where.c_str());
      code = kInterrupted;
    } else if (!o.video.empty() && !r.video_written) {
      std::cerr << "error: " << r.video_message << "\n";
      code = kFailed;
    }
  }
  if (record_file.has_parent_path()) std::filesystem::create_directories(record_file.parent_path());
  write_file_atomic(record_file, record.dump(2) + "\n");
  std::printf("config    %s\n", record_file.string().c_str());
  return code;
}

}  // namespace

Runner register_render(CLI::App& root) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* sub = root.add_subcommand(
      "render", "Render a path file's motion off-screen: frame strip, PNG sequence, MP4 video");
  o->app = sub;
  sub->footer(
      "SDF and oracle settings default to the sidecar's 'setup' (how the path was planned); "
      "options given here override them. Lengths are in normalized units (docs/render.md).");
  sub->add_option("path", o->path_file, "path file (its sidecar <path>.json names the problem)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--problem", o->problem_file,
                  "problem file (instance.json, scene or OMPL.app .cfg; default: the sidecar's "
                  "problem_file; the sidecar is then optional)");
  // Options that show their default in --help.
  auto opt = [sub](const char* name, auto& value, const char* help, const char* group) {
    sub->add_option(name, value, help)->capture_default_str()->group(group);
  };
  sub->add_option("--strip", o->strip, "write a frame strip PNG")->group("Strip");
  opt("--panels", o->config.panels, "strip panels (start, tight passages, spread, goal)", "Strip");
  opt("--columns", o->config.columns, "strip panels a row (0 = one row)", "Strip");
  opt("--tight-gap", o->config.tight_gap,
      "clearance below which a pose counts as tight (normalized; 0 = 3 delta)", "Strip");
  sub->add_option("--sequence", o->sequence_dir, "write numbered PNGs into this folder")
      ->group("Sequence");
  opt("--every", o->sequence.every, "every k-th pose of the densified path", "Sequence");
  opt("--step", o->sequence.step, "densify step (normalized units; 0 = file poses)", "Sequence");
  sub->add_option("--video", o->video, "write an MP4 (needs ffmpeg)")->group("Sequence");
  opt("--fps", o->sequence.fps, "video frame rate", "Sequence");
  opt("--encode-threads", o->config.encode_threads, "PNG encoder threads (0 = all cores)",
      "Sequence");
  opt("--png-level", o->config.png_level, "PNG zlib level 0-9", "View");
  opt("--size", o->size, "frame (panel) size WxH", "View");
  opt("--azimuth", o->config.azimuth, "camera azimuth, degrees", "View");
  opt("--elevation", o->config.elevation, "camera elevation, degrees (< 0 looks down)", "View");
  opt("--distance", o->config.distance, "camera distance (normalized; 0 = fit)", "View");
  opt("--margin", o->config.margin, "fitted size factor (< 1 zooms in, crops the parts)", "View");
  opt("--fovy", o->config.fovy, "vertical field of view, degrees", "View");
  opt("--camera", o->camera,
      "'follow': strip panels framed on the parts at their pose, sequences follow the parts; "
      "'fixed': one camera for all (see --framing)",
      "View");
  opt("--framing", o->framing,
      "fixed camera: fit to the whole 'path' or the 'assembly' (with --camera fixed)", "View");
  opt("--follow-window", o->sequence.follow_seconds,
      "following camera: frame the parts over this many seconds of video either side", "Sequence");
  opt("--static-color", o->static_colour, "static part colour (#rrggbb or r,g,b)", "View");
  opt("--moving-color", o->moving_colour, "moving part colour", "View");
  opt("--static-alpha", o->static_alpha, "static part opacity (see inside with < 1)", "View");
  opt("--msaa", o->config.msaa, "anti-aliasing samples (0 = off)", "View");
  sub->add_flag("--no-shadows", o->no_shadows, "no shadows (faster)")->group("View");
  sub->add_flag("--contacts", o->config.show_contacts, "mark contact samples in red")
      ->group("View");
  sub->add_flag("--no-labels", o->no_labels, "no panel labels or frame captions")->group("View");
  add_setup_options(*sub, o->setup);
  return [o]() { return run_render(*o); };
}

}  // namespace cmg::app
