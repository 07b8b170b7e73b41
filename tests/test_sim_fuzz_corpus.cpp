// The sidecar fuzz corpus and regressions, replayed in the ordinary build (fuzz_corpus.h); a
// test_sim_ file because the set-up reader is part of cmg_sim.
#include "fuzz/sidecar_input.h"
#include "tests/fuzz_corpus.h"
#include "tests/test_helpers.h"

namespace cmg::test {
namespace {

TEST(FuzzCorpus, SidecarsLoadOrRaiseInputError) {
  const auto dir = scratch_dir("fuzz_corpus_sidecar");
  const auto path_file = dir / "input.path";
  const CorpusOutcome o = replay_corpus("sidecar", dir, "input.path.json",
                                        [&](const std::filesystem::path&) {
                                          fuzz::read_sidecar_input(path_file);
                                        });
  EXPECT_GT(o.accepted, 0) << "no sidecar seed loads";
  EXPECT_GT(o.rejected, 0) << "no sidecar seed is rejected";
}

}  // namespace
}  // namespace cmg::test
