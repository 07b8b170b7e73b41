#include "app/options.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "models/error.h"
#include "models/mesh_repair.h"
#include "models/path.h"

namespace cmg::app {

const CLI::Validator kNonNegativeInteger(
    [](std::string& value) -> std::string {
      const bool digits =
          !value.empty() && value.find_first_not_of("0123456789") == std::string::npos;
      if (!digits) return "must be a non-negative integer, got " + value;
      // Larger values were silently saturated to 2^64 - 1 by the conversion.
      errno = 0;
      std::strtoull(value.c_str(), nullptr, 10);
      return errno == ERANGE ? "must be at most 18446744073709551615 (2^64 - 1), got " + value
                             : std::string();
    },
    "");

const CLI::Validator kBooleanWord(
    [](std::string& value) -> std::string {
      std::string v = value;
      for (char& ch : v) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      for (const char* w : {"true", "false", "yes", "no", "on", "off", "1", "0"})
        if (v == w) return std::string();
      return "must be true or false (or yes/no, on/off, 1/0), got " + value;
    },
    "");

void add_setup_options(CLI::App& app, SetupOptions& o) {
  auto& c = o.config;
  app.add_option("--sdf-resolution", c.sdf.resolution, "SDF grid nodes along the longest axis")
      ->capture_default_str()
      ->group("SDF");
  app.add_option("--sdf-padding", c.sdf.padding,
                 "padding around each part's bounding box (normalized units)")
      ->capture_default_str()
      ->group("SDF");
  app.add_option("--sdf-band", c.sdf.band_voxels, "exact-distance band half-width (voxels)")
      ->capture_default_str()
      ->group("SDF");
  app.add_option("--threads", c.sdf.threads,
                 "worker threads (0 = all cores, or $OMP_NUM_THREADS when set)")
      ->capture_default_str();
  app.add_option("--cache-dir", o.cache_dir,
                 "SDF cache folder (default $CMG_CACHE_DIR, $XDG_CACHE_HOME/cmg or ~/.cache/cmg)")
      ->group("SDF");
  app.add_flag("--no-cache", o.no_cache, "always rebuild the SDF grids")->group("SDF");
  app.add_option("--samples", c.samples, "surface samples per part")
      ->capture_default_str()
      ->group("Oracle");
  app.add_option("--sample-seed", c.sample_seed, "surface sampling seed")
      ->check(kNonNegativeInteger)
      ->capture_default_str()
      ->group("Oracle");
  app.add_option(
         "--feature-samples", c.feature_samples,
         "also sample crease vertices and edges, where polyhedra penetrate deepest (true/false)")
      ->check(kBooleanWord)
      ->capture_default_str()
      ->group("Oracle");
  app.add_option("--crease-angle", c.features.crease_angle_deg,
                 "feature samples: edges whose faces meet at more than this (degrees)")
      ->capture_default_str()
      ->group("Oracle");
  app.add_option("--edge-spacing", c.features.edge_spacing,
                 "feature samples: max spacing of points along a crease (normalized units)")
      ->capture_default_str()
      ->group("Oracle");
  app.add_option("--delta", c.oracle.delta,
                 "allowed penetration (normalized units): valid iff F(q) > -delta")
      ->capture_default_str()
      ->group("Oracle");
  app.add_option("--reverse", c.oracle.reverse,
                 "also check static samples in the moving part's SDF (true/false)")
      ->check(kBooleanWord)
      ->capture_default_str()
      ->group("Oracle");
}

void apply_sidecar_setup(const nlohmann::json& sidecar, const CLI::App& app, SetupOptions& o) {
  if (!sidecar.contains("setup") || !sidecar["setup"].is_object()) return;
  const auto& s = sidecar["setup"];
  auto take = [&](const char* option, const nlohmann::json& value, auto& field) {
    if (app.count(option) == 0 && !value.is_null())
      field = value.get<std::decay_t<decltype(field)>>();
  };
  const nlohmann::json none;
  try {
    const auto& sdf = s.value("sdf", nlohmann::json::object());
    const auto& oracle = s.value("oracle", nlohmann::json::object());
    take("--sdf-resolution", sdf.value("resolution", none), o.config.sdf.resolution);
    take("--sdf-padding", sdf.value("padding", none), o.config.sdf.padding);
    take("--sdf-band", sdf.value("band_voxels", none), o.config.sdf.band_voxels);
    take("--delta", oracle.value("delta", none), o.config.oracle.delta);
    take("--reverse", oracle.value("reverse", none), o.config.oracle.reverse);
    take("--samples", s.value("samples", none), o.config.samples);
    take("--sample-seed", s.value("sample_seed", none), o.config.sample_seed);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("path sidecar: bad 'setup': " + std::string(e.what()));
  }
}

PathSource path_source(const std::string& path_file, const std::string& problem_file) {
  PathSource s;
  s.sidecar = nlohmann::json::object();
  const bool has_sidecar = std::filesystem::exists(sidecar_file(path_file));
  if (problem_file.empty() && !has_sidecar)
    throw InputError("path sidecar not found: " + sidecar_file(path_file).string() +
                     " (it names the problem; written by `cmg plan`); or pass --problem");
  if (has_sidecar) s.sidecar = read_sidecar(path_file);
  s.problem_file = !problem_file.empty()
                       ? std::filesystem::path(problem_file)
                       : sidecar_problem_file(s.sidecar, path_file, "; or pass --problem");
  return s;
}

void warn_if_rescaled(const nlohmann::json& sidecar, const Normalization& normalization) {
  const auto& planned = sidecar.value("normalization", nlohmann::json::object());
  if (planned.contains("scale") && planned["scale"].is_number() &&
      std::abs(planned["scale"].get<double>() / normalization.scale - 1) > 1e-6)
    std::cerr << "warning: the path was written for a problem of another size (normalization "
                 "scale differs); is --problem / problem_file the right one?\n";
}

void add_exact_check_options(CLI::App& app, ExactPathConfig& c) {
  app.add_option("--exact-samples", c.area_samples,
                 "exact check of the path: area samples per part (plus every vertex) whose exact "
                 "depth is computed at the deep poses; 0 = off")
      ->capture_default_str()
      ->group("Exact check");
  app.add_option("--exact-below", c.check_below,
                 "exact check: only poses with F below -this x delta (in [0, 1))")
      ->capture_default_str()
      ->group("Exact check");
}

std::vector<std::string> given_options(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* opt : app.get_options())
    if (opt->count() > 0) names.push_back(opt->get_name());
  return names;
}

void check_closed_meshes(const Problem& problem) {
  for (const auto* r : {&problem.static_report, &problem.moving_report}) {
    const std::string part = r == &problem.static_report ? "static" : "moving";
    if (r->closed() && r->sign == SignMethod::ray_parity) {
      if (r->repair.changed)
        std::cerr << "note: " << part << " mesh " << r->source
                  << " repaired: " << repair_summary(*r) << "\n";
      continue;
    }
    require_inside(*r, part + " mesh");
    std::cerr << "warning: " << part << " mesh " << r->source << ": " << r->summary()
              << "; inside by the winding number (the surface is open, or shells overlap or "
                 "self-intersect), depths near those places are less certain\n";
  }
}

}  // namespace cmg::app
