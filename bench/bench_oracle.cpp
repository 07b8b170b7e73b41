// Benchmarks of the foundation (issue: SDF grid and clearance oracle):
//  1. SDF build time at the default resolution and the max error against exact distance at
//     random off-node points (brute force over all triangles), for chosen dataset parts;
//  2. oracle query speed on configurations near contact (start perturbed) and uniform ones,
//     side by side with FCL 0.7 mesh-mesh collide on the same configurations, with verdict
//     agreement.
//  3. with --poses FILE --problem FILE: the batch clearance of the poses in FILE (rows x y z qx qy
//     qz qw, the .path layout) on the problem's default set-up, as the Python package's
//     Problem.clearance computes it (planner/geometry/pose_clearance.h), --repeats times
//     (docs/python.md).
// Usage: bench_oracle [--dataset DIR] [--resolution N] [--points N] [--queries N] [items...]
//   item = <instance>:<static|moving>   (default: 09301:static abc_light:static az:moving)
#include <fcl/fcl.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "models/problem.h"
#include "models/surface_sampler.h"
#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/pose_clearance.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/pipeline/plan_options.h"

namespace {

using namespace cmg;
using clock_type = std::chrono::steady_clock;

double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::ptrdiff_t>(p * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}
double median(std::vector<double> v) {
  return quantile(std::move(v), 0.5);
}

struct Args {
  std::string dataset = "../shared/datasets/rotational";
  int resolution = 240;
  int points = 10000;
  int queries = 100000;
  std::vector<std::string> items;
};

Eigen::Vector3d random_rotation_vector(std::mt19937_64& rng, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)) * scale;
}

// Part 1: build time and accuracy of one part's grid.
void bench_sdf(const Args& a, const std::string& instance, const std::string& part) {
  const Problem problem = load_problem(a.dataset + "/" + instance + "/instance.json");
  const NormalizedProblem n = normalize(problem);
  const Mesh& mesh = part == "moving" ? n.moving_part : n.static_part;
  SdfGridConfig config;
  config.resolution = a.resolution;
  SdfBuildStats stats;
  const auto t0 = clock_type::now();
  const SdfGrid grid = SdfGrid::build(mesh, config, &stats);
  const double wall = seconds_since(t0);

  // Random points in the grid box, off the nodes; exact signed distance by brute force.
  std::mt19937_64 rng(42);
  const Eigen::Vector3d lo = grid.origin().cast<double>();
  const Eigen::Vector3d hi =
      lo + grid.spacing() * (grid.dims() - Eigen::Vector3i::Ones()).cast<double>();
  std::vector<Eigen::Vector3d> pts(a.points);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& p : pts) p = lo + (hi - lo).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
  // Half of the points near the surface, where contacts are decided.
  const SurfaceSamples near = sample_surface(mesh, a.points / 2, 43);
  std::normal_distribution<double> off(0.0, grid.band() / 2);
  for (int i = 0; i < a.points / 2; ++i)
    pts[i] = near.points[i].cast<double>() + Eigen::Vector3d(off(rng), off(rng), off(rng));
  std::vector<double> exact(pts.size());
  const auto t1 = clock_type::now();
#pragma omp parallel for schedule(dynamic, 16)
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double d = brute_force_distance(mesh, pts[i]);
    exact[i] = winding_number(mesh, pts[i]) > 0.5 ? -d : d;
  }
  const double brute_seconds = seconds_since(t1);
  double max_band = 0, max_all = 0, sum = 0;
  int in_band = 0, sign_errors = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double g = grid.value(pts[i].cast<float>());
    const double err = std::abs(g - exact[i]);
    max_all = std::max(max_all, err);
    sum += err;
    if (std::abs(exact[i]) < grid.band()) {
      max_band = std::max(max_band, err);
      ++in_band;
    }
    if (std::abs(exact[i]) > 2 * grid.spacing() && (g < 0) != (exact[i] < 0)) ++sign_errors;
  }
  std::printf(
      "SDF %-10s %-6s %6zu tris  %dx%dx%d  build %.2f s (band %.2f sign %.2f far %.2f)  "
      "L=%.3f h=%.5f  max err: band %.2e (%d pts) all %.2e = %.2f h  mean %.1e  sign errors %d  "
      "[brute force %.1f s]\n",
      instance.c_str(), part.c_str(), mesh.triangles.size(), grid.dims()[0], grid.dims()[1],
      grid.dims()[2], wall, stats.band_seconds, stats.sign_seconds, stats.far_seconds,
      grid.lipschitz(), grid.spacing(), max_band, in_band, max_all, max_all / grid.spacing(),
      sum / pts.size(), sign_errors, brute_seconds);
}

std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> fcl_model(const Mesh& m) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> t;
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  model->beginModel();
  model->addSubModel(v, t);
  model->endModel();
  return model;
}

// Part 2: query speed and agreement with FCL on one instance.
void bench_queries(const Args& a, const std::string& instance) {
  const Problem problem = load_problem(a.dataset + "/" + instance + "/instance.json");
  const NormalizedProblem n = normalize(problem);
  SdfGridConfig config;
  config.resolution = a.resolution;
  auto grid = std::make_shared<const SdfGrid>(SdfGrid::build(n.static_part, config));
  const SurfaceSamples samples = sample_surface(n.moving_part, 10000, 1);
  OracleConfig oc;
  const ClearanceOracle oracle(grid, samples.points, oc);
  // prepare_problem's default moving set: the same area samples followed by the feature points.
  std::vector<Eigen::Vector3f> with_features = samples.points;
  const SurfaceSamples features = sample_features(n.moving_part, FeatureSampling{});
  with_features.insert(with_features.end(), features.points.begin(), features.points.end());
  const ClearanceOracle oracle_features(grid, with_features, oc);

  fcl::CollisionObjectd static_obj(fcl_model(n.static_part), fcl::Transform3d::Identity());
  fcl::CollisionObjectd moving_obj(fcl_model(n.moving_part), fcl::Transform3d::Identity());

  std::mt19937_64 rng(7);
  std::vector<Eigen::Isometry3d> near(a.queries), uniform(a.queries);
  std::normal_distribution<double> nt(0.0, 0.01);
  for (auto& q : near) {
    q = n.start.isometry();
    q.translation() += Eigen::Vector3d(nt(rng), nt(rng), nt(rng));
    const Eigen::Vector3d w = random_rotation_vector(rng, 0.02);
    q.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * q.linear();
  }
  std::uniform_real_distribution<double> ut(-1.0, 1.0);
  std::srand(7);  // Eigen's UnitRandom draws from std::rand
  for (auto& q : uniform) {
    q = Eigen::Isometry3d::Identity();
    q.translation() = Eigen::Vector3d(ut(rng), ut(rng), ut(rng));
    q.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  }

  for (const auto* set : {&near, &uniform}) {
    const char* label = set == &near ? "near-contact" : "uniform";
    std::vector<double> t_valid, t_exact, t_fcl, t_valid_features, t_exact_features;
    std::vector<double> t_valid_yes, t_valid_no;  // validity time split by verdict
    t_valid.reserve(set->size());
    t_exact.reserve(set->size());
    t_fcl.reserve(set->size());
    int ours_valid = 0, fcl_free = 0, agree = 0, disagree_within = 0, disagree_beyond = 0;
    double worst_beyond = 0;
    std::uint64_t valid_points = 0, valid_spheres = 0, valid_boxes = 0, exact_points = 0;
    int no_grid_read = 0;  // validity queries decided by the surface boxes alone
    for (const auto& q : *set) {
      OracleCounters before = oracle_counters();
      auto t0 = clock_type::now();
      const bool valid = oracle.is_valid(q);
      t_valid.push_back(seconds_since(t0));
      (valid ? t_valid_yes : t_valid_no).push_back(t_valid.back());
      valid_points += oracle_counters().points - before.points;
      valid_spheres += oracle_counters().sphere_tests - before.sphere_tests;
      valid_boxes += oracle_counters().box_tests - before.box_tests;
      no_grid_read += oracle_counters().sphere_tests == before.sphere_tests &&
                      oracle_counters().points == before.points;
      before = oracle_counters();
      t0 = clock_type::now();
      const double f = oracle.clearance(q);
      t_exact.push_back(seconds_since(t0));
      exact_points += oracle_counters().points - before.points;
      t0 = clock_type::now();
      const bool valid_features = oracle_features.is_valid(q);
      t_valid_features.push_back(seconds_since(t0));
      t0 = clock_type::now();
      const double f_features = oracle_features.clearance(q);
      t_exact_features.push_back(seconds_since(t0));
      // More samples can only lower F; keeps the calls from being optimized away.
      if (f_features > f || (valid_features && !valid)) std::fprintf(stderr, "inconsistent\n");
      moving_obj.setTransform(q);
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      t0 = clock_type::now();
      fcl::collide(&static_obj, &moving_obj, request, result);
      t_fcl.push_back(seconds_since(t0));
      const bool free = !result.isCollision();
      ours_valid += valid;
      fcl_free += free;
      if (valid == free) {
        ++agree;
      } else if (std::abs(f) <= oc.delta + grid->spacing()) {
        ++disagree_within;  // both answers are defensible within the allowance
      } else {
        ++disagree_beyond;
        worst_beyond = std::max(worst_beyond, std::abs(f));
      }
    }
    const double mv = median(t_valid) * 1e6, me = median(t_exact) * 1e6, mf = median(t_fcl) * 1e6;
    std::printf(
        "Q %-10s %-12s n=%zu  median us: valid %.2f  exact F %.2f  FCL collide %.2f  "
        "ratio FCL/valid %.1fx FCL/exact %.2fx  valid %d / FCL free %d  agree %.2f%%  "
        "disagree within delta+h %d, beyond %d (max |F| %.4f)\n",
        instance.c_str(), label, set->size(), mv, me, mf, mf / mv, mf / me, ours_valid, fcl_free,
        100.0 * agree / set->size(), disagree_within, disagree_beyond, worst_beyond);
    std::printf(
        "  mean work per query: validity %.0f box tests + %.0f spheres + %.0f points (%.1f%% "
        "decided without a grid read), exact F %.0f points\n",
        double(valid_boxes) / set->size(), double(valid_spheres) / set->size(),
        double(valid_points) / set->size(), 100.0 * no_grid_read / set->size(),
        double(exact_points) / set->size());
    std::printf("  validity median us by verdict: valid %.2f (%zu), invalid %.2f (%zu)\n",
                median(t_valid_yes) * 1e6, t_valid_yes.size(), median(t_valid_no) * 1e6,
                t_valid_no.size());
    std::printf(
        "  quantiles us (10/25/50/75/90%%): validity %.2f/%.2f/%.2f/%.2f/%.2f  FCL "
        "%.2f/%.2f/%.2f/%.2f/%.2f\n",
        quantile(t_valid, 0.1) * 1e6, quantile(t_valid, 0.25) * 1e6, quantile(t_valid, 0.5) * 1e6,
        quantile(t_valid, 0.75) * 1e6, quantile(t_valid, 0.9) * 1e6, quantile(t_fcl, 0.1) * 1e6,
        quantile(t_fcl, 0.25) * 1e6, quantile(t_fcl, 0.5) * 1e6, quantile(t_fcl, 0.75) * 1e6,
        quantile(t_fcl, 0.9) * 1e6);
    std::printf("  with feature samples (%zu + %zu points): median us: valid %.2f  exact F %.2f\n",
                samples.points.size(), features.points.size(), median(t_valid_features) * 1e6,
                median(t_exact_features) * 1e6);
  }
}

// Part 3: Problem.clearance's C++ side on the same poses as a Python run.
void bench_pose_file(const std::string& problem_file, const std::string& pose_file, int repeats) {
  const PreparedProblem p = prepare_problem(load_problem(problem_file), resolve(SetupOptions{}));
  std::vector<double> poses;
  std::FILE* f = std::fopen(pose_file.c_str(), "r");
  if (!f) throw std::runtime_error("cannot open " + pose_file);
  double v;
  while (std::fscanf(f, "%lf", &v) == 1) poses.push_back(v);
  std::fclose(f);
  if (poses.empty() || poses.size() % 7 != 0)
    throw std::runtime_error(pose_file + ": expected rows of 7 numbers");
  const std::size_t n = poses.size() / 7;
  std::vector<double> out(n);
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = clock_type::now();
    clearance_of_poses(p, poses.data(), n, out.data());
    times.push_back(seconds_since(t0));
    std::printf("run %d: %zu poses in %.4f s\n", r, n, times.back());
  }
  double sum = 0;
  for (double c : out) sum += c;
  std::printf("poses %zu  median %.4f s  min %.4f s  (checksum %.17g)\n", n, median(times),
              *std::min_element(times.begin(), times.end()), sum);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  bool queries_only = false, sdf_only = false;
  std::vector<std::string> query_instances;
  std::string pose_file, problem_file;
  int repeats = 7;
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "missing value after %s\n", s.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (s == "--dataset")
      a.dataset = next();
    else if (s == "--resolution")
      a.resolution = std::stoi(next());
    else if (s == "--points")
      a.points = std::stoi(next());
    else if (s == "--queries")
      a.queries = std::stoi(next());
    else if (s == "--query-instance")
      query_instances.push_back(next());
    else if (s == "--queries-only")
      queries_only = true;
    else if (s == "--sdf-only")
      sdf_only = true;
    else if (s == "--poses")
      pose_file = next();
    else if (s == "--problem")
      problem_file = next();
    else if (s == "--repeats")
      repeats = std::stoi(next());
    else if (s == "--help" || s == "-h") {
      std::printf(
          "bench_oracle [--dataset DIR (../shared/datasets/rotational)] [--resolution N (240)]\n"
          "             [--points N (10000)] [--queries N (100000)] [--query-instance NAME]...\n"
          "             [--sdf-only | --queries-only] [instance:static|moving ...]\n"
          "bench_oracle --poses FILE --problem FILE [--repeats N (7)]\n");
      return 0;
    } else
      a.items.push_back(s);
  }
  if (!pose_file.empty()) try {
      std::printf("# threads %d\n", omp_get_max_threads());
      bench_pose_file(problem_file, pose_file, repeats);
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  if (a.items.empty()) a.items = {"09301:static", "abc_light:static", "az:moving"};
  if (query_instances.empty()) query_instances = {"09301", "abc_light", "az", "alpha"};
  std::printf("# threads %d, resolution %d\n", omp_get_max_threads(), a.resolution);
  try {
    if (!queries_only)
      for (const auto& item : a.items) {
        const auto colon = item.find(':');
        bench_sdf(a, item.substr(0, colon),
                  colon == std::string::npos ? "static" : item.substr(colon + 1));
      }
    if (!sdf_only)
      for (const auto& inst : query_instances) bench_queries(a, inst);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
