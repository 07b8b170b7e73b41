// Fuzz target: benchmark sweep specs.
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file = [] {
    cmg::fuzz::write_bench_spec_neighbours(cmg::fuzz::scratch_dir());
    return cmg::fuzz::scratch_dir() / "spec.json";
  }();
  cmg::fuzz::write_bytes(file, data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::load_bench_spec_input(file); });
}
