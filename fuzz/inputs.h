#pragma once
// What each fuzz target does with one input file: the same calls the CLI makes on outside bytes.
// Shared by the libFuzzer targets (fuzz_*.cpp) and the GoogleTest that replays the seed corpora
// and regressions (tests/test_fuzz_corpus.cpp), so both check the same thing. InputError is the
// expected rejection; anything else escaping is a finding.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench/harness/spec.h"
#include "models/mesh.h"
#include "models/path.h"
#include "models/problem.h"

namespace cmg::fuzz {

/// A mesh file through load_mesh (assimp, then welding and validation).
inline void load_mesh_input(const std::filesystem::path& file) {
  MeshReport report;
  const Mesh mesh = load_mesh(file, report);
  (void)report.summary();
  (void)mesh.centroid();
}

/// Writes 0.obj and 1.obj (unit cubes) next to where problem inputs go, so an instance that
/// names them gets past the mesh loading to the pose and normalization checks.
inline void write_problem_neighbours(const std::filesystem::path& dir) {
  constexpr const char* kCubeObj =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
      "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
      "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  for (const char* name : {"0.obj", "1.obj"}) std::ofstream(dir / name) << kCubeObj;
}

/// An instance.json or scene file through load_problem and normalize, as `cmg plan` starts.
inline void load_problem_input(const std::filesystem::path& file) {
  const Problem problem = load_problem(file);
  (void)normalize(problem);
}

/// A path file through read_path and densify (`cmg replay`'s steps, here 0.05 input units).
inline void read_path_input(const std::filesystem::path& file) {
  const Path path = read_path(file);
  (void)densify(path, 0.05, 0.05);
}

/// The sidecar of `path_file` as `cmg replay` starts reading it: read_sidecar and its
/// problem_file. Its "setup" object goes to sim::setup_from_json (sim/replay_report.cpp), which
/// is not fuzzed: that file's object needs sim/convex_decomposition.cpp and through it qhull.
inline void read_sidecar_input(const std::filesystem::path& path_file) {
  const nlohmann::json sidecar = read_sidecar(path_file);
  (void)sidecar_problem_file(sidecar, path_file);
}

/// Writes instance.json next to where spec inputs go, for specs that name it.
inline void write_bench_spec_neighbours(const std::filesystem::path& dir) {
  std::ofstream(dir / "instance.json") << "{}\n";
}

/// A benchmark spec as `cmg bench run` reads it: load_spec, validate, resolve (instances
/// relative to the spec's folder), then the `cmg plan` arguments and the spec hash.
inline void load_bench_spec_input(const std::filesystem::path& file) {
  bench::BenchSpec spec = bench::load_spec(file);
  bench::validate(spec, {"cmg", "trrrt", "rrt"});
  spec = bench::resolve(spec);
  for (const auto& p : spec.planners) (void)bench::plan_arguments(p.params);
  (void)bench::plan_arguments(spec.params);
  (void)bench::spec_hash(spec);
}

}  // namespace cmg::fuzz
