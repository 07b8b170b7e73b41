# libFuzzer targets (docs/reliability.md): one per reader of outside bytes. Built only with
# -DCMG_FUZZ=ON and clang (scripts/fuzz.sh); the libraries they link are compiled with
# -fsanitize=fuzzer-no-link,address,undefined by the top-level CMakeLists.txt.

# cmg_fuzz_target(<name> <source> <libraries...>): the binary fuzz_<name>; its seed corpus is
# tests/fuzz/<name>/ and its dictionary, if any, tests/fuzz/<name>.dict.
function(cmg_fuzz_target name source)
  add_executable(fuzz_${name} ${source})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_property(GLOBAL APPEND PROPERTY CMG_FUZZ_TARGETS ${name})
endfunction()

foreach(format obj stl ply off dae)
  cmg_fuzz_target(mesh_${format} fuzz_mesh.cpp cmg_models)
  target_compile_definitions(fuzz_mesh_${format} PRIVATE CMG_FUZZ_MESH_EXTENSION=".${format}")
endforeach()
# Problem files: instance.json and scene files, and OMPL.app problem files (.cfg) through the
# same load_problem (it dispatches on the extension).
cmg_fuzz_target(problem fuzz_problem.cpp cmg_models)
cmg_fuzz_target(cfg fuzz_problem.cpp cmg_models)
target_compile_definitions(fuzz_cfg PRIVATE CMG_FUZZ_PROBLEM_FILE="problem.cfg")
cmg_fuzz_target(path fuzz_path.cpp cmg_models)
# The sidecar's "setup" reader (sim::setup_from_json) is not in it: sim/replay_report.cpp needs
# sim/convex_decomposition.cpp and qhull (docs/reliability.md).
cmg_fuzz_target(sidecar fuzz_sidecar.cpp cmg_models)
cmg_fuzz_target(bench_spec fuzz_bench_spec.cpp cmg_bench)

# scripts/fuzz.sh reads the list of targets from this file.
get_property(targets GLOBAL PROPERTY CMG_FUZZ_TARGETS)
string(REPLACE ";" "\n" targets_text "${targets}")
file(WRITE ${PROJECT_BINARY_DIR}/fuzz_targets.txt "${targets_text}\n")
