// Google Benchmark microbenchmarks of the planner's kernels on the built-in ring_on_rod puzzle
// (no dataset needed): SDF trilinear query, exact F(q), validity query, exact nearest neighbour
// on 10^4 / 10^5 nodes, one contact-aware extension, one Refine level of the subdivision sampler.
//   build/bench/bench_micro [--benchmark_filter=REGEX] [--benchmark_format=json]
#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <vector>

#include "models/problem.h"
#include "planner/geometry/metric.h"
#include "planner/geometry/problem_setup.h"
#include "planner/search/contact_extender.h"
#include "planner/search/nearest_neighbor.h"
#include "planner/search/state_validity.h"
#include "planner/search/subdivision_sampler.h"

namespace {

using namespace cmg;

/// The puzzle, prepared once (SDF 240^3 as in the planner's default, no cache).
struct Fixture {
  PreparedProblem p;
  Config start, goal;
  std::vector<Config> near_contact;  ///< start perturbed by ~delta: the expensive queries
  std::vector<Config> uniform;       ///< anywhere in the workspace: mostly far from contact
  Fixture() {
    SetupConfig sc;
    sc.sdf.threads = 1;
    p = prepare_problem(load_problem(CMG_SOURCE_DIR "/scenes/ring_on_rod.json"), sc);
    start = pose_to_config(p.normalized.start);
    goal = pose_to_config(p.normalized.goal);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0.0, 0.01);
    ChartBounds bounds;
    for (int i = 0; i < 1024; ++i) {
      Config q = start;
      for (int k = 0; k < 6; ++k) q[k] += n(rng);
      near_contact.push_back(q);
      uniform.push_back(random_config(rng, bounds));
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_SdfTrilinear(benchmark::State& state) {
  const SdfGrid& g = fixture().p.oracle->static_sdf();
  std::mt19937_64 rng(1);
  std::vector<Eigen::Vector3f> pts;
  const Eigen::Vector3f size =
      (g.dims().cast<float>() - Eigen::Vector3f::Ones()) * static_cast<float>(g.spacing());
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (int i = 0; i < 4096; ++i)
    pts.push_back(g.origin() + Eigen::Vector3f(u(rng), u(rng), u(rng)).cwiseProduct(size));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(g.value(pts[i++ & 4095]));
}
BENCHMARK(BM_SdfTrilinear);

/// One oracle query per iteration over 1024 configurations near contact (range 1) or uniform (0).
template <class Query>
void oracle_loop(benchmark::State& state, Query query) {
  const auto& f = fixture();
  const auto& qs = state.range(0) ? f.near_contact : f.uniform;
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(query(*f.p.oracle, qs[i++ & 1023]));
  state.SetLabel(state.range(0) ? "near contact" : "uniform");
}

/// Exact F(q) (forward direction: moving samples in the static part's grid).
void BM_ClearanceExact(benchmark::State& state) {
  oracle_loop(state, [](const ClearanceOracle& o, const Config& q) { return o.clearance(q); });
}
BENCHMARK(BM_ClearanceExact)->Arg(1)->Arg(0);

/// F(q) > -delta with early exits, both directions (what the planner asks most).
void BM_ValidityQuery(benchmark::State& state) {
  oracle_loop(state, [](const ClearanceOracle& o, const Config& q) { return o.is_valid(q); });
}
BENCHMARK(BM_ValidityQuery)->Arg(1)->Arg(0);

void BM_NearestNeighbor(benchmark::State& state) {
  std::mt19937_64 rng(3);
  ChartBounds bounds;
  NearestNeighbors nn;
  for (int64_t i = 0; i < state.range(0); ++i) nn.add(random_config(rng, bounds));
  nn.build();  // steady state of a large tree queried often (see nearest_neighbor.h)
  std::vector<Config> queries;
  for (int i = 0; i < 256; ++i) queries.push_back(random_config(rng, bounds));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(nn.nearest(queries[i++ & 255]));
}
BENCHMARK(BM_NearestNeighbor)
    ->Arg(10'000)
    ->Arg(100'000)
    ->Arg(1'000'000)
    ->Unit(benchmark::kMicrosecond);

// Between random rotations the planner's tree is not indexed (nearest_neighbor.h): a query
// scans every point. The float pre-filtered scan against the plain double scan it replaced
// (the baseline, same points and queries, same answers).
std::vector<Config> scan_points(int64_t n) {
  std::mt19937_64 rng(5);
  ChartBounds bounds;
  std::vector<Config> points;
  for (int64_t i = 0; i < n; ++i) points.push_back(random_config(rng, bounds));
  return points;
}

void BM_NearestNeighborScan(benchmark::State& state) {
  const auto points = scan_points(state.range(0));
  NearestNeighbors nn;
  nn.rebuild(points);
  std::mt19937_64 rng(6);
  std::vector<Config> queries;
  for (int i = 0; i < 256; ++i) queries.push_back(random_config(rng, ChartBounds{}));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(nn.find(queries[i++ & 255]));
}
BENCHMARK(BM_NearestNeighborScan)->Arg(100'000)->Arg(600'000)->Unit(benchmark::kMicrosecond);

void BM_NearestNeighborScanDoubleBaseline(benchmark::State& state) {
  const auto points = scan_points(state.range(0));
  std::mt19937_64 rng(6);
  std::vector<Config> queries;
  for (int i = 0; i < 256; ++i) queries.push_back(random_config(rng, ChartBounds{}));
  std::size_t i = 0;
  for (auto _ : state) {
    const Config& q = queries[i++ & 255];
    double best = std::numeric_limits<double>::infinity();
    int best_i = -1;
    for (std::size_t p = 0; p < points.size(); ++p) {
      double d = 0.0;
      for (int a = 0; a < 6; ++a) {
        double t = std::abs(points[p][a] - q[a]);
        if (a >= 3) t = std::min(t, 2.0 * M_PI - t);
        d += t * t;
      }
      if (d < best) {
        best = d;
        best_i = static_cast<int>(p);
      }
    }
    benchmark::DoNotOptimize(best_i);
  }
}
BENCHMARK(BM_NearestNeighborScanDoubleBaseline)
    ->Arg(100'000)
    ->Arg(600'000)
    ->Unit(benchmark::kMicrosecond);

// The planner's case: a k-d tree over the points, then a random rotation re-expresses every
// point and the tree is refitted (rebuild()); queries afterwards. Compare BM_NearestNeighborScan
// (what a query cost when a rotation dropped the tree) and BM_NearestNeighborRefit (the refit).
void BM_NearestNeighborAfterRotation(benchmark::State& state) {
  auto points = scan_points(state.range(0));
  NearestNeighbors nn;
  nn.rebuild(points);
  nn.build();
  std::mt19937_64 rng(7);
  const Eigen::Matrix3d r = random_rotation(rng);
  for (auto& p : points) p = rotate_config(r, p);
  nn.rebuild(points);
  std::vector<Config> queries;
  for (int i = 0; i < 256; ++i) queries.push_back(random_config(rng, ChartBounds{}));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(nn.find(queries[i++ & 255]));
}
BENCHMARK(BM_NearestNeighborAfterRotation)
    ->Arg(100'000)
    ->Arg(600'000)
    ->Unit(benchmark::kMicrosecond);

void BM_NearestNeighborRefit(benchmark::State& state) {
  auto points = scan_points(state.range(0));
  NearestNeighbors nn;
  nn.rebuild(points);
  nn.build();
  for (auto _ : state) nn.rebuild(points);
}
BENCHMARK(BM_NearestNeighborRefit)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

// Rebuild after a random rotation (every point changes): the k-d tree over all of them.
void BM_NearestNeighborRebuild(benchmark::State& state) {
  std::mt19937_64 rng(4);
  ChartBounds bounds;
  std::vector<Config> points;
  for (int64_t i = 0; i < state.range(0); ++i) points.push_back(random_config(rng, bounds));
  NearestNeighbors nn;
  for (auto _ : state) {
    nn.rebuild(points);
    nn.build();
  }
}
BENCHMARK(BM_NearestNeighborRebuild)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_ContactExtension(benchmark::State& state) {
  const auto& f = fixture();
  StateValidity sv(*f.p.oracle);
  ExtendConfig ec;
  ec.contact_aware = state.range(0) != 0;
  const ContactExtender ext(sv, ec);
  ExtendWorkspace ws;
  ExtendStats stats;
  std::vector<Config> chain;
  std::mt19937_64 rng(5);
  ChartBounds bounds;
  for (auto _ : state) {
    chain.clear();
    ext.extend(f.start, random_config(rng, bounds), chain, ws, stats);
    benchmark::DoNotOptimize(chain.data());
  }
  state.counters["steps/ext"] =
      static_cast<double>(stats.steps) / static_cast<double>(stats.extensions);
  state.SetLabel(ec.contact_aware ? "contact-aware, from the start pose" : "straight steps");
}
BENCHMARK(BM_ContactExtension)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_RefineLevel(benchmark::State& state) {
  const auto& f = fixture();
  const ClearanceOracle& oracle = *f.p.oracle;
  auto near = [&oracle](const Config& q, double r) {
    const Eigen::Isometry3d pose = config_to_isometry(q);
    return !oracle.is_above_forward(pose, r) && oracle.is_above_forward(pose, -r);
  };
  SubdivisionSampler base{ChartBounds{}};
  for (int64_t i = 0; i < state.range(0); ++i) base.refine(near, 1);
  std::size_t boxes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    SubdivisionSampler s = base;
    state.ResumeTiming();
    s.refine(near, 1);
    boxes = s.size();
  }
  state.counters["boxes_in"] = static_cast<double>(base.size());
  state.counters["boxes_out"] = static_cast<double>(boxes);
}
BENCHMARK(BM_RefineLevel)->Arg(8)->Arg(12)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
