// Fuzz target: OMPL.app problem files (.cfg) through load_problem, as `cmg plan FILE.cfg` starts.
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = [] {
    cmg::fuzz::write_problem_neighbours(cmg::fuzz::scratch_dir());
    return cmg::fuzz::scratch_dir() / "problem.cfg";
  }();
  cmg::fuzz::write_bytes(file, data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::load_problem_input(file); });
}
