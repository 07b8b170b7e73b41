#pragma once
// Replays the fuzz seed corpora and regressions (tests/fuzz/<target>/, tests/fuzz/regressions/
// <target>/) through the fuzz targets' own input functions (fuzz/inputs.h) in the ordinary build,
// so a fixed finding stays fixed without clang or libFuzzer (docs/reliability.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "models/error.h"

namespace cmg::test {

struct CorpusOutcome {
  int accepted = 0;  ///< loaded without an exception
  int rejected = 0;  ///< InputError
};

/// Copies every file of the target's seed and regression folders to `scratch / input_name` (the
/// name the fuzz target gives its input) and calls `load(scratch / input_name)`. An exception
/// other than InputError fails the test, naming the file.
inline CorpusOutcome replay_corpus(const std::string& target, const std::filesystem::path& scratch,
                                   const std::string& input_name,
                                   const std::function<void(const std::filesystem::path&)>& load) {
  namespace fs = std::filesystem;
  CorpusOutcome outcome;
  const fs::path root = fs::path(CMG_SOURCE_DIR) / "tests" / "fuzz";
  for (const fs::path& dir : {root / target, root / "regressions" / target}) {
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const fs::path input = scratch / input_name;
      fs::copy_file(entry.path(), input, fs::copy_options::overwrite_existing);
      try {
        load(input);
        ++outcome.accepted;
      } catch (const InputError&) {
        ++outcome.rejected;
      } catch (const std::exception& e) {
        ADD_FAILURE() << entry.path() << ": " << typeid(e).name() << ": " << e.what();
      }
    }
  }
  return outcome;
}

}  // namespace cmg::test
