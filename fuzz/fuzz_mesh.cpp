// Fuzz target: mesh files through load_mesh. One binary per format: CMG_FUZZ_MESH_EXTENSION
// (".obj", ".stl", ".ply", ".off", ".dae") is the file name assimp sees, so each corpus stays one format.
#include "fuzz/fuzz_common.h"
#include "fuzz/inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = cmg::fuzz::scratch_dir() / ("input" CMG_FUZZ_MESH_EXTENSION);
  cmg::fuzz::write_bytes(file, data, size);
  return cmg::fuzz::expect_input_errors_only([&] { cmg::fuzz::load_mesh_input(file); });
}
