// The fuzz targets' seed corpora and regressions, replayed in the ordinary build (fuzz_corpus.h).
// Each corpus holds valid inputs and near misses: both outcomes must occur, else the seeds no
// longer test what they were made for.
#include "fuzz/inputs.h"
#include "tests/fuzz_corpus.h"
#include "tests/test_helpers.h"

namespace cmg::test {
namespace {

void expect_both_outcomes(const CorpusOutcome& o, const std::string& target) {
  EXPECT_GT(o.accepted, 0) << target << ": no seed loads";
  EXPECT_GT(o.rejected, 0) << target << ": no seed is rejected";
}

TEST(FuzzCorpus, MeshFilesLoadOrRaiseInputError) {
  for (const std::string format : {"obj", "stl", "ply", "off", "dae"}) {
    const auto dir = scratch_dir("fuzz_corpus_mesh_" + format);
    expect_both_outcomes(
        replay_corpus("mesh_" + format, dir, "input." + format, fuzz::load_mesh_input),
        "mesh_" + format);
  }
}

TEST(FuzzCorpus, ProblemFilesLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_problem");
  fuzz::write_problem_neighbours(dir);
  expect_both_outcomes(replay_corpus("problem", dir, "instance.json", fuzz::load_problem_input),
                       "problem");
}

TEST(FuzzCorpus, OmplAppProblemFilesLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_cfg");
  fuzz::write_problem_neighbours(dir);
  expect_both_outcomes(replay_corpus("cfg", dir, "problem.cfg", fuzz::load_problem_input), "cfg");
}

TEST(FuzzCorpus, PathFilesLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_path");
  expect_both_outcomes(replay_corpus("path", dir, "input.path", fuzz::read_path_input), "path");
}

TEST(FuzzCorpus, SidecarsLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_sidecar");
  const auto path_file = dir / "input.path";
  expect_both_outcomes(replay_corpus("sidecar", dir, "input.path.json",
                                     [&](const std::filesystem::path&) {
                                       fuzz::read_sidecar_input(path_file);
                                     }),
                       "sidecar");
}

TEST(FuzzCorpus, BenchSpecsLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_bench_spec");
  fuzz::write_bench_spec_neighbours(dir);
  expect_both_outcomes(
      replay_corpus("bench_spec", dir, "spec.json", fuzz::load_bench_spec_input), "bench_spec");
}

}  // namespace
}  // namespace cmg::test
