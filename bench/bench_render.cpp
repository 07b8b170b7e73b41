// Benchmark of render/ (issue 5): frames per second of a 640x480 image sequence written to disk,
// with and without shadows and anti-aliasing, on 1 and 2 PNG encoder threads; GL render time
// and PNG encode time measured separately (render-only and encode-only loops as well).
// Usage: bench_render [--scene FILE] [--frames N] [--size WxH] [--out DIR] [--png-level L]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>

#include "models/problem.h"
#include "render/render.h"
#include "render/scene_renderer.h"

namespace {

using namespace cmg;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

struct Args {
  std::string scene = CMG_SOURCE_DIR "/scenes/ring_on_rod.json";
  int frames = 120;
  std::string size = "640x480";
  std::string out = "bench-render-out";
  int png_level = 1;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--scene")
      a.scene = v;
    else if (k == "--frames")
      a.frames = std::stoi(v);
    else if (k == "--size")
      a.size = v;
    else if (k == "--out")
      a.out = v;
    else if (k == "--png-level")
      a.png_level = std::stoi(v);
    else
      throw std::runtime_error("unknown option " + k);
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) try {
  const Args args = parse(argc, argv);
  SetupConfig setup;
  setup.sdf.resolution = 64;  // the oracle is not what is measured
  setup.samples = 2000;
  const PreparedProblem p = prepare_problem(load_problem(args.scene), setup);
  // Start to goal in a straight line, densified to exactly `frames` poses (render ignores
  // collisions).
  Path line;
  for (int i = 0; i < args.frames; ++i) {
    const double t = static_cast<double>(i) / (args.frames - 1);
    Pose q;
    q.position = (1 - t) * p.problem.start.position + t * p.problem.goal.position;
    q.orientation = p.problem.start.orientation.slerp(t, p.problem.goal.orientation);
    line.poses.push_back(q);
  }
  const auto size = parse_size(args.size);
  std::printf("scene %s: %zu + %zu triangles, %d frames %dx%d, PNG level %d\n",
              p.problem.name.c_str(), p.normalized.static_part.triangles.size(),
              p.normalized.moving_part.triangles.size(), args.frames, size[0], size[1],
              args.png_level);
  std::printf("%-22s %7s %11s %11s %12s %10s\n", "quality", "threads", "render ms", "encode ms",
              "wall ms/frm", "frames/s");
  for (const bool hq : {true, false}) {
    RenderConfig c;
    c.width = size[0];
    c.height = size[1];
    c.shadows = hq;
    c.msaa = hq ? 4 : 0;
    c.png_level = args.png_level;
    const char* quality = hq ? "shadows + 4x MSAA" : "no shadows, no MSAA";
    // Render only (one GL context, read-back included).
    {
      const auto samples = sample_path(p, line, 0, 1, false);
      SceneRenderer r(p.normalized.static_part, p.normalized.moving_part,
                      path_camera(p, samples, c), c);
      RgbImage img;
      r.render(samples[0].pose, img);  // warm-up
      const auto t0 = clock_type::now();
      for (const auto& s : samples) r.render(s.pose, img);
      const double sec = seconds_since(t0);
      std::printf("%-22s %7s %11.2f %11s %12.2f %10.1f\n", quality, "render",
                  1e3 * sec / args.frames, "-", 1e3 * sec / args.frames, args.frames / sec);
      const auto t1 = clock_type::now();
      std::size_t bytes = 0;
      for (int i = 0; i < 20; ++i) bytes += encode_png(img, args.png_level).size();
      const double enc = seconds_since(t1) / 20;
      std::printf("%-22s %7s %11s %11.2f %12.2f %10.1f   (%.0f kB a frame)\n", quality, "encode",
                  "-", 1e3 * enc, 1e3 * enc, 1 / enc, bytes / 20 / 1e3);
    }
    for (const int threads : {1, 2}) {
      c.encode_threads = threads;
      SequenceConfig s;
      s.dir = args.out;
      s.step = 0;  // the file's poses: exactly `frames`
      const SequenceResult r = render_sequence(p, line, c, s);
      std::printf("%-22s %7d %11.2f %11.2f %12.2f %10.1f\n", quality, threads,
                  1e3 * r.render_seconds / r.frames, 1e3 * r.encode_seconds / r.frames,
                  1e3 * r.wall_seconds / r.frames, r.frames / r.wall_seconds);
    }
  }
  std::printf(
      "(render/encode ms: per frame, encode summed over threads; frames/s: written to "
      "disk, wall clock)\n");
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "bench_render: %s\n", e.what());
  return 1;
}
