#include "planner/geometry/problem_setup.h"

#include <chrono>
#include <cstdlib>

#include "models/error.h"
#include "models/stop_flag.h"

namespace cmg {

nlohmann::json to_json(const SdfGridConfig& c) {
  return {{"resolution", c.resolution},
          {"padding", c.padding},
          {"band_voxels", c.band_voxels},
          {"threads", c.threads}};
}

nlohmann::json to_json(const OracleConfig& c) {
  return {{"delta", c.delta}, {"reverse", c.reverse}};
}

nlohmann::json to_json(const SetupConfig& c) {
  return {{"sdf", to_json(c.sdf)},
          {"oracle", to_json(c.oracle)},
          {"samples", c.samples},
          {"sample_seed", c.sample_seed},
          {"feature_samples", c.feature_samples},
          {"crease_angle_deg", c.features.crease_angle_deg},
          {"edge_spacing", c.features.edge_spacing},
          {"cache_dir", c.cache_dir.string()}};
}

void validate(const SetupConfig& c, bool from_cli) {
  auto fail = [from_cli](const char* option, const char* key, const std::string& rule,
                         double value) {
    throw InputError((from_cli ? std::string(option) : "sidecar setup." + std::string(key)) +
                     " must be " + rule + ", got " + message_number(value));
  };
  if (c.samples < 1 || c.samples > 10'000'000)
    fail("--samples", "samples", "in [1, 10000000]", c.samples);
  if (!(c.features.edge_spacing >= 1e-4 && c.features.edge_spacing <= 1.0))
    fail("--edge-spacing", "edge_spacing", "in [0.0001, 1] (normalized units)",
         c.features.edge_spacing);
  if (!(c.features.crease_angle_deg >= 0.0 && c.features.crease_angle_deg < 180.0))
    fail("--crease-angle", "crease_angle_deg", "in [0, 180) degrees", c.features.crease_angle_deg);
  // A sidecar's delta is the replay's allowance: 1e20 passed every path.
  if (!(c.oracle.delta >= 0.0 && c.oracle.delta < 1.0))
    fail("--delta", "oracle.delta", "in [0, 1) (normalized units)", c.oracle.delta);
  if (c.sdf.threads < 0 || c.sdf.threads > 1024)  // 1e9 made libgomp allocate 224 GB
    fail("--threads", "sdf.threads", "in [0, 1024] (0 = all cores)", c.sdf.threads);
}

std::filesystem::path default_cache_dir() {
  if (const char* d = std::getenv("CMG_CACHE_DIR"); d && *d) return d;
  if (const char* d = std::getenv("XDG_CACHE_HOME"); d && *d)
    return std::filesystem::path(d) / "cmg";
  if (const char* d = std::getenv("HOME"); d && *d)
    return std::filesystem::path(d) / ".cache" / "cmg";
  return std::filesystem::temp_directory_path() / "cmg-cache";
}

PreparedProblem prepare_problem(Problem problem, const SetupConfig& config,
                                const std::atomic<bool>* stop) {
  using clock = std::chrono::steady_clock;
  PreparedProblem out;
  out.problem = std::move(problem);
  out.normalized = normalize(out.problem);

  // Each part's sign method follows from its repair report (ray parity only for one closed,
  // non-overlapping surface).
  auto build = [&](const Mesh& mesh, SignMethod sign, SdfBuildStats& stats) {
    SdfGridConfig sdf = config.sdf;
    sdf.sign = sign;
    if (config.cache_dir.empty())
      return std::make_shared<const SdfGrid>(SdfGrid::build(mesh, sdf, &stats, stop));
    return std::make_shared<const SdfGrid>(
        SdfGrid::build_cached(mesh, sdf, config.cache_dir, &stats, stop));
  };
  try {
    out.static_sdf =
        build(out.normalized.static_part, out.problem.static_report.sign, out.static_sdf_stats);
    if (config.oracle.reverse)
      out.moving_sdf =
          build(out.normalized.moving_part, out.problem.moving_report.sign, out.moving_sdf_stats);
  } catch (const Interrupted&) {
    out.static_sdf.reset();  // (a finished static grid is cached; it is not half of a set-up)
    out.interrupted = true;
    return out;
  }

  const auto t0 = clock::now();
  // Area samples, then the feature points where polyhedra penetrate deepest (surface_sampler.h).
  auto samples = [&](const Mesh& mesh, std::uint64_t seed, std::size_t& features) {
    SurfaceSamples s = sample_surface(mesh, config.samples, seed);
    if (!config.feature_samples) return s;
    SurfaceSamples f = sample_features(mesh, config.features);
    features = f.points.size();
    s.points.insert(s.points.end(), f.points.begin(), f.points.end());
    s.normals.insert(s.normals.end(), f.normals.begin(), f.normals.end());
    s.triangles.insert(s.triangles.end(), f.triangles.begin(), f.triangles.end());
    return s;
  };
  out.moving_samples =
      samples(out.normalized.moving_part, config.sample_seed, out.moving_feature_samples);
  if (config.oracle.reverse)
    out.static_samples =
        samples(out.normalized.static_part, config.sample_seed + 1, out.static_feature_samples);
  out.sampling_seconds = std::chrono::duration<double>(clock::now() - t0).count();

  out.oracle =
      std::make_unique<ClearanceOracle>(out.static_sdf, out.moving_samples.points, config.oracle,
                                        out.moving_sdf, out.static_samples.points);
  return out;
}

}  // namespace cmg
