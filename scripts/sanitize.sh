#!/usr/bin/env bash
# Builds the project with sanitizers and runs the test suite (or part of it) under them.
# Usage: scripts/sanitize.sh address,undefined|thread [ctest args, e.g. -R 'Mesh|Problem']
#   address,undefined (or address, undefined): clang++-14, build-asan/
#   thread: clang++-14 with LLVM's libomp and its Archer tool (libgomp is not instrumented, so
#           TSan cannot see OpenMP's synchronization; Archer tells TSan about it), build-tsan/
# Environment: CMG_JOBS (build jobs, default nproc), CMG_SANITIZE_TESTS (a regex on test file
# names: build only those test files, the libraries and the `cmg` executable),
# CMG_SANITIZE_CMAKE_ARGS (extra cmake arguments, e.g. "-DCMG_BUILD_SIM=OFF -DCMG_BUILD_RENDER=OFF").
# docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
SANITIZERS="$1"
shift
case "$SANITIZERS" in
  address | undefined | address,undefined | undefined,address) DIR=build-asan ;;
  thread) DIR=build-tsan ;;
  *) echo "sanitize.sh: unknown sanitizers '$SANITIZERS' (address,undefined or thread)" >&2; exit 2 ;;
esac
# clang++-14 for both: g++ 12 with -fsanitize=undefined compiles the CGAL/Eigen-heavy files
# several times slower, and the thread build needs LLVM's libomp (below).
COMPILER=(-DCMAKE_CXX_COMPILER=clang++-14)
for p in clang-14 libomp-14-dev libclang-rt-14-dev; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    SUDO=""; if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -q
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends \
      clang-14 libomp-14-dev libclang-rt-14-dev
    break
  fi
done
JOBS="${CMG_JOBS:-$(nproc)}"
GENERATOR=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$DIR/CMakeCache.txt" ]; then GENERATOR=(-G Ninja); fi
# -O1: sanitized code at -O0 makes the planner tests several times slower; asserts stay on.
# -gline-tables-only: file:line in every report, without the full debug information's compile time.
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
# The benchmark programs are not tests: not built here (CMG_BUILD_BENCH=OFF).
BUILD_START=$(date +%s)
# shellcheck disable=SC2086
cmake -S . -B "$DIR" "${GENERATOR[@]}" "${COMPILER[@]}" "${LAUNCHER[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMG_SANITIZE="$SANITIZERS" \
  -DCMG_BUILD_BENCH=OFF -DCMG_TEST_ONLY="${CMG_SANITIZE_TESTS:-}" ${CMG_SANITIZE_CMAKE_ARGS:-}
if [ -n "${CMG_SANITIZE_TESTS:-}" ]; then
  cmake --build "$DIR" -j "$JOBS" --target cmg_tests cmg  # the CLI tests run `cmg`
else
  cmake --build "$DIR" -j "$JOBS"
fi
BUILD_SECONDS=$(($(date +%s) - BUILD_START))

# Findings end the process with a report and a non-zero exit, so the test fails.
export ASAN_OPTIONS="detect_leaks=1:check_initialization_order=1:strict_init_order=1:abort_on_error=0:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:ignore_noninstrumented_modules=1"
if [ "$SANITIZERS" = thread ]; then export OMP_TOOL_LIBRARIES=/usr/lib/llvm-14/lib/libarcher.so; fi
export CMG_CACHE_DIR="$PWD/$DIR/test-cache"
TEST_START=$(date +%s)
status=0
ctest --test-dir "$DIR" --output-on-failure -j "$JOBS" --timeout 1800 "$@" || status=$?
echo "sanitize.sh $SANITIZERS: build ${BUILD_SECONDS} s, tests $(($(date +%s) - TEST_START)) s (wall)"
exit "$status"
