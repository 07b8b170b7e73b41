#!/usr/bin/env bash
# Exact point depth along every solved path of a sweep (bench/path_depth.cpp): one summary line
# per run, "<run> planner-min exact-min optimism pose". Writes <run>/path_depth.txt.
# Usage: bench/path_depth_all.sh SWEEP_OUT_DIR [BUILD_DIR] [extra bench_path_depth args...]
set -euo pipefail
out=${1:?usage: $0 SWEEP_OUT_DIR [BUILD_DIR] [args...]}
build=${2:-build}
shift $(( $# >= 2 ? 2 : 1 ))
for run in "$out"/runs/*/; do
  path=$(ls "$run"*.path 2>/dev/null | head -1) || true
  [ -n "$path" ] || continue
  "$build/bench/bench_path_depth" "$path" --worst 1000000 "$@" > "$run/path_depth.txt.tmp"
  mv "$run/path_depth.txt.tmp" "$run/path_depth.txt"
  printf '%s %s\n' "$(basename "$run")" "$(grep '^# summary' "$run/path_depth.txt" | cut -c12-)"
done
