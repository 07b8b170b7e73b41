// cmg.replay, cmg.render_strip and cmg.render_frames: the sim/ and render/ library calls that
// `cmg replay`, `cmg render` and `cmg plan --verify/--render` make.
#include <algorithm>

#include "models/error.h"
#include "models/stop_flag.h"
#include "python/bindings.h"
#ifdef CMG_SIM
#include "sim/replay.h"
#include "sim/replay_input.h"
#endif
#ifdef CMG_RENDER
#include "render/render.h"
#include "render/scene_renderer.h"
#endif

namespace cmg::python {
namespace {

// The problem and path to replay or draw: a PlanResult's, or a .path file's (with its sidecar).
struct Shown {
  std::shared_ptr<PreparedProblem> prepared;
  Path path;
  std::string goal_test = "pose";
  bool strict = false;
  CertifierConfig certify;
  SetupConfig setup;
};

Shown shown(const py::object& what, int threads) {
  Shown s;
  if (py::isinstance<PyPlanResult>(what)) {
    const PlanRun& run = *what.cast<const PyPlanResult&>().run;
    if (!run.have_path)
      throw InputError("the plan result has no path (" + run.search.message + ")");
    s.prepared = run.prepared;
    s.path = run.best.path;
    s.path.frame = run.prepared->problem.path_frame;  // the motion its file's readers see
    s.goal_test = run.config.goal_test;
    s.strict = run.options.strict;  // a strict plan is proved strictly, as --verify does
    s.certify = run.options.certify;
    s.setup = run.setup;
    return s;
  }
#ifdef CMG_SIM
  const auto file = existing_file(what, "path file");
  sim::ReplayInputOptions o;
  o.threads = threads;
  sim::ReplayInput in = run_interruptible([&](const std::atomic<bool>* stop) {  // grids built
    sim::ReplayInput r = sim::read_replay_input(file, o, stop);
    if (r.prepared->interrupted) throw Interrupted("interrupted while building the SDF grids");
    return r;
  });
  s.prepared = in.prepared;
  s.path = in.path;
  s.goal_test = in.goal_test;
  s.strict = in.strict;
  s.setup = in.setup;
  return s;
#else
  (void)threads;
  throw InputError("reading a path file needs the sim library (configure with -DCMG_BUILD_SIM=ON)");
#endif
}

#ifdef CMG_RENDER
py::array_t<std::uint8_t> image_array(const RgbImage& image) {
  py::array_t<std::uint8_t> a({static_cast<py::ssize_t>(image.height),
                               static_cast<py::ssize_t>(image.width), py::ssize_t{3}});
  std::copy(image.pixels.begin(), image.pixels.end(), a.mutable_data());
  return a;
}

RenderConfig render_config(int width, int height) {
  RenderConfig c;
  c.width = width;
  c.height = height;
  validate(c);
  return c;
}
#endif

}  // namespace

void bind_show(py::module_& m) {
#ifdef CMG_SIM
  m.def(
      "replay",
      [](const py::object& what, bool dynamic, int threads) {
        const Shown s = shown(what, threads);
        sim::ReplayConfig rc;
        rc.cache_dir = s.setup.cache_dir;
        rc.threads = threads > 0 ? threads : s.setup.sdf.threads;
        rc.goal_test = s.goal_test;
        rc.strict = s.strict;
        rc.certify = s.certify;
        rc.dynamic = dynamic;
        const sim::ReplayReport report = run_interruptible([&](const std::atomic<bool>* stop) {
          return sim::replay_path(*s.prepared, s.path, rc, stop);
        });
        return to_python(sim::to_json(report));
      },
      py::arg("result_or_path_file"), py::arg("dynamic") = false, py::arg("threads") = 0,
      "Proves a path as `cmg replay` does (SDF oracle, MuJoCo on convex pieces, FCL on the\n"
      "meshes at every densified pose; with dynamic=True MuJoCo also drags the part along it):\n"
      "a PlanResult's path, or a .path file with its .path.json sidecar. Returns the replay\n"
      "report (what `cmg plan --verify` writes as <name>.replay.json) as a dict; its 'verdict'\n"
      "is 'pass', 'fail' or 'interrupted'. Ctrl-C raises KeyboardInterrupt.");
#endif
#ifdef CMG_RENDER
  m.def(
      "render_strip",
      [](const py::object& what, int width, int height, int panels, int columns) {
        const Shown s = shown(what, 0);
        RenderConfig c = render_config(width, height);
        c.panels = panels;
        c.columns = columns;
        validate(c);
        StripResult r;
        {
          py::gil_scoped_release release;
          r = render_strip(*s.prepared, s.path, c, {});
        }
        return image_array(r.image);
      },
      py::arg("result_or_path_file"), py::arg("width") = 640, py::arg("height") = 480,
      py::arg("panels") = 6, py::arg("columns") = 0,
      "The frame strip `cmg render --strip` writes (start, the tightest passages, free moves,\n"
      "goal), as an (H, W, 3) uint8 array; width and height are one panel's.");
  m.def(
      "render_frames",
      [](const py::object& what, int count, int width, int height) {
        if (count < 1) throw InputError("render_frames: count must be at least 1");
        const Shown s = shown(what, 0);
        const RenderConfig c = render_config(width, height);
        std::vector<RgbImage> frames;
        {
          py::gil_scoped_release release;
          const SequenceConfig seq;
          const auto samples = sample_path(*s.prepared, s.path, seq.step, seq.max_rotation, false);
          std::vector<std::size_t> picks;
          const std::size_t last = samples.size() - 1;
          for (int k = 0; k < count; ++k)
            picks.push_back(count == 1 ? last
                                       : static_cast<std::size_t>(std::llround(
                                             static_cast<double>(k) * last / (count - 1))));
          const auto cameras = sequence_cameras(*s.prepared, samples, picks, c, seq);
          SceneRenderer renderer(s.prepared->normalized.static_part,
                                 s.prepared->normalized.moving_part, cameras.front(), c);
          frames.resize(picks.size());
          for (std::size_t k = 0; k < picks.size(); ++k) {
            renderer.set_camera(cameras[k]);
            renderer.render(samples[picks[k]].pose, frames[k]);
          }
        }
        py::array_t<std::uint8_t> out({static_cast<py::ssize_t>(frames.size()),
                                       static_cast<py::ssize_t>(height),
                                       static_cast<py::ssize_t>(width), py::ssize_t{3}});
        std::uint8_t* dst = out.mutable_data();
        for (const RgbImage& f : frames) dst = std::copy(f.pixels.begin(), f.pixels.end(), dst);
        return out;
      },
      py::arg("result_or_path_file"), py::arg("count") = 8, py::arg("width") = 320,
      py::arg("height") = 240,
      "`count` frames evenly spaced along the path (the first at the start, the last at the\n"
      "goal), rendered as `cmg render --sequence` renders them, as an (count, H, W, 3) uint8\n"
      "array.");
#endif
  (void)m;
}

}  // namespace cmg::python
