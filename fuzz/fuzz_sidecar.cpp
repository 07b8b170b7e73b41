// Fuzz target: a path's JSON sidecar (the bytes are "<path>.json").
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path_file = cmg::fuzz::scratch_dir() / "input.path";
  cmg::fuzz::write_bytes(cmg::sidecar_file(path_file), data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::read_sidecar_input(path_file); });
}
