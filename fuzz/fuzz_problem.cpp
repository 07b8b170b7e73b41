// Fuzz targets: problem files (dataset instance.json, scene files with built-in puzzle generators;
// fuzz_cfg: OMPL.app .cfg files).
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

// The file name load_problem sees: its extension picks the reader (fuzz_cfg: "problem.cfg").
#ifndef CMG_FUZZ_PROBLEM_FILE
#define CMG_FUZZ_PROBLEM_FILE "instance.json"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = [] {
    cmg::fuzz::write_problem_neighbours(cmg::fuzz::scratch_dir());
    return cmg::fuzz::scratch_dir() / CMG_FUZZ_PROBLEM_FILE;
  }();
  cmg::fuzz::write_bytes(file, data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::load_problem_input(file); });
}
