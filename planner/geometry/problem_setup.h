#pragma once
// From a loaded Problem to everything a query needs: normalization, SDF grids (cached), surface
// samples and the clearance oracle. Shared by every command (inspect, plan, bench).
#include <atomic>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "models/problem.h"
#include "models/surface_sampler.h"
#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/sdf_grid.h"

namespace cmg {

struct SetupConfig {
  SdfGridConfig sdf;  ///< both parts' grids
  OracleConfig oracle;
  int samples = 10000;              ///< surface samples per part (paper: 10,000)
  std::uint64_t sample_seed = 1;    ///< surface sampling seed
  bool feature_samples = true;      ///< add crease vertices and edge points to both sample sets
  FeatureSampling features;         ///< edge_spacing in normalized units
  std::filesystem::path cache_dir;  ///< empty: no SDF cache
};

nlohmann::json to_json(const SdfGridConfig& c);
nlohmann::json to_json(const OracleConfig& c);
nlohmann::json to_json(const SetupConfig& c);

/// Throws InputError for a value out of range, as the command line and a path's sidecar give
/// them: names are the options (`--samples`) when `from_cli`, else `sidecar setup.<key>`.
void validate(const SetupConfig& c, bool from_cli);

/// Default cache folder: $CMG_CACHE_DIR, else $XDG_CACHE_HOME/cmg, else $HOME/.cache/cmg.
std::filesystem::path default_cache_dir();

struct PreparedProblem {
  Problem problem;  ///< input units
  NormalizedProblem normalized;
  std::shared_ptr<const SdfGrid> static_sdf;
  std::shared_ptr<const SdfGrid> moving_sdf;  ///< null when the reverse direction is off
  SurfaceSamples moving_samples;  ///< moving part, centroid frame, normalized (area, then features)
  SurfaceSamples static_samples;  ///< static part, world frame, normalized (area, then features)
  std::size_t moving_feature_samples = 0;  ///< of which crease vertices and edge points
  std::size_t static_feature_samples = 0;
  std::unique_ptr<ClearanceOracle> oracle;
  SdfBuildStats static_sdf_stats;
  SdfBuildStats moving_sdf_stats;
  double sampling_seconds = 0.0;
  double load_seconds = 0.0;
  /// The stop flag ended a grid build: only `problem` and `normalized` are set (no grids,
  /// samples or oracle), and the SDF cache got no grid of that build.
  bool interrupted = false;
};

/// Normalizes, builds or loads the grids, samples both surfaces and builds the oracle. `stop`
/// (may be null) is polled by the grid builds (SdfGrid::build): once it is set the result is
/// `interrupted`.
PreparedProblem prepare_problem(Problem problem, const SetupConfig& config,
                                const std::atomic<bool>* stop = nullptr);

}  // namespace cmg
