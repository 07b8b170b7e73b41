// Ctrl-C while an SDF grid is built: every pass polls the stop flag, an interrupted build throws
// Interrupted and leaves nothing in the cache, the set-up says it was interrupted, and `cmg plan`
// stopped there writes its report and exits 130 at once.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "models/problem.h"
#include "models/sanitizer_build.h"
#include "models/stop_flag.h"
#include "planner/geometry/problem_setup.h"
#include "planner/geometry/sdf_grid.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Clock = std::chrono::steady_clock;
double seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// The files under `dir` (none when it does not exist), space-separated.
std::string files_in(const std::filesystem::path& dir) {
  std::string names;
  if (!std::filesystem::exists(dir)) return names;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    names += (names.empty() ? "" : " ") + e.path().filename().string();
  return names;
}

// A torus of many triangles, open along one ring of faces when `open` (its sign then comes from
// the winding number: the boundary makes that pass evaluate nodes exactly).
Mesh test_mesh(bool open) {
  Mesh m = test::torus_mesh(0.6, 0.25, 96, 48);
  if (open) m.triangles.resize(m.triangles.size() - 2 * 48);
  return m;
}

TEST(GridInterrupt, AFlagSetBeforehandStopsTheBuildAndCachesNothing) {
  const auto cache = test::scratch_dir("grid_interrupt_before");
  const std::atomic<bool> stop{true};
  SdfGridConfig c;
  c.resolution = 64;
  EXPECT_THROW(SdfGrid::build(test_mesh(false), c, nullptr, &stop), Interrupted);
  SdfBuildStats stats;
  EXPECT_THROW(SdfGrid::build_cached(test_mesh(false), c, cache, &stats, &stop), Interrupted);
  EXPECT_EQ(files_in(cache), "");
  // Without a stop the same call builds and caches the grid.
  const std::atomic<bool> go{false};
  const SdfGrid g = SdfGrid::build_cached(test_mesh(false), c, cache, &stats, &go);
  EXPECT_FALSE(g.data().empty());
  EXPECT_EQ(files_in(cache), std::filesystem::path(stats.cache_file).filename().string());

  // The set-up: interrupted, no grid, no oracle; the problem and its normalization are kept.
  Problem problem = load_problem(std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json");
  SetupConfig setup;
  setup.sdf.resolution = 32;
  setup.cache_dir = test::scratch_dir("grid_interrupt_setup");
  const PreparedProblem p = prepare_problem(problem, setup, &stop);
  EXPECT_TRUE(p.interrupted);
  EXPECT_FALSE(p.static_sdf || p.moving_sdf || p.oracle);
  EXPECT_GT(p.normalized.normalization.scale, 0.0);
  EXPECT_EQ(files_in(setup.cache_dir), "");
  EXPECT_FALSE(prepare_problem(problem, setup, &go).interrupted);
}

// The flag set half-way through each pass (band, sign, far field) of a build, timed from an
// uninterrupted build of the same grid: the build must throw within a quarter of what was left
// of that pass (and within 1 s), so a pass that did not poll fails. Passes shorter than 0.4 s
// (a fast machine) make the check weak: the test then says so.
void expect_every_pass_stops(bool open) {
  const Mesh mesh = test_mesh(open);
  SdfGridConfig c;
  // Sanitized code runs 5-10x slower: at 320^3 the winding-number case took over 600 s under
  // ASan+UBSan; 160^3 (an eighth of the nodes) keeps its passes long enough to check there.
  c.resolution = kShadowMemorySanitizer ? 160 : 320;
  c.threads = 2;
  c.sign = open ? SignMethod::winding_number : SignMethod::ray_parity;
  SdfBuildStats ref;
  SdfGrid::build(mesh, c, &ref);
  const double setup_s = ref.seconds - ref.band_seconds - ref.sign_seconds - ref.far_seconds;
  const struct {
    const char* name;
    double start, length;
  } passes[] = {{"band", setup_s, ref.band_seconds},
                {"sign", setup_s + ref.band_seconds, ref.sign_seconds},
                {"far", setup_s + ref.band_seconds + ref.sign_seconds, ref.far_seconds}};
  for (const auto& pass : passes) {
    // Half-way through the pass; earlier again if the build ends first (the load may drop).
    double delay = pass.start + pass.length / 2;
    bool interrupted = false;
    double latency = 0.0;
    for (int attempt = 0; attempt < 3 && !interrupted; ++attempt, delay /= 2) {
      std::atomic<bool> stop{false};
      Clock::time_point set_at{};
      std::thread timer([&] {
        std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        set_at = Clock::now();
        stop = true;
      });
      try {
        SdfGrid::build(mesh, c, nullptr, &stop);
      } catch (const Interrupted&) {
        interrupted = true;
      }
      const Clock::time_point ended = Clock::now();
      timer.join();
      latency = seconds(ended - set_at);
    }
    ASSERT_TRUE(interrupted) << pass.name << ": every build ended before the flag was set";
    const double left = pass.length / 2;
    EXPECT_LT(latency, std::min(1.0, std::max(0.1, left / 4)))
        << pass.name << " pass (" << (open ? "winding number" : "ray parity") << "): " << left
        << " s of it were left";
    std::printf("[ note ] %s pass (%.3f s): stopped %.3f s after the flag%s\n", pass.name,
                pass.length, latency, left < 0.4 ? " (a short pass: a weak check)" : "");
  }
}

TEST(GridInterrupt, EveryRayParityPassStopsSoon) {
  expect_every_pass_stops(false);
}

TEST(GridInterrupt, EveryWindingNumberPassStopsSoon) {
  expect_every_pass_stops(true);
}

std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// `cmg plan` at a 400^3 grid into a fresh cache, Ctrl-C 1 s into the build (over 10 s on the
// 2-core machine unpolled: the run then went on until both grids were built): it exits 130 within
// 3 s, reports the interrupt, and the cache holds no grid (neither file nor temporary).
TEST(GridInterrupt, CtrlCDuringTheGridBuildOfCmgPlanStopsItAndCachesNothing) {
  const auto dir = test::scratch_dir("grid_interrupt_plan");
  const auto cache = dir / "cache";
  const auto out = dir / "out";
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  test::CmgProcess plan(dir / "log", {"plan", problem, "--sdf-resolution", "400", "--cache-dir",
                                      cache.string(), "--threads", "2", "--out", out.string()});
  // The line before the set-up starts.
  ASSERT_TRUE(plan.wait_for("plan: time limit")) << plan.log();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto sent = Clock::now();
  EXPECT_EQ(plan.interrupt(), 130) << plan.log();
  const double latency = seconds(Clock::now() - sent);
  EXPECT_LT(latency, 3.0) << plan.log();
  EXPECT_NE(plan.log().find("INTERRUPTED, not solved"), std::string::npos) << plan.log();
  EXPECT_EQ(files_in(cache), "");
  const auto report = nlohmann::json::parse(slurp(out / "peg_in_hole.path.json"));
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_EQ(report["status"], "interrupted");
  EXPECT_TRUE(report["interrupted"].get<bool>());
  EXPECT_EQ(report["message"], "interrupted while building the SDF grids: nothing planned");
  EXPECT_TRUE(report["start_clearance"].is_null());
  EXPECT_EQ(report["setup"]["sdf"]["resolution"], 400);
  EXPECT_EQ(report["counts"]["iterations"], 0);
  EXPECT_TRUE(std::filesystem::exists(out / "config.json"));
  EXPECT_FALSE(std::filesystem::exists(out / "peg_in_hole.path"));
  std::printf("[ note ] cmg plan ended %.3f s after SIGINT during the grid build\n", latency);
}

}  // namespace
}  // namespace cmg
