// Fuzz target: path files (OMPL.app text, one pose per line).
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = cmg::fuzz::scratch_dir() / "input.path";
  cmg::fuzz::write_bytes(file, data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::read_path_input(file); });
}
