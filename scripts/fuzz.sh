#!/usr/bin/env bash
# Builds the libFuzzer targets (clang-14, -fsanitize=fuzzer,address,undefined) in build-fuzz/ and
# runs each for a while. Usage: scripts/fuzz.sh [seconds per target, default 60] [target...]
# Seeds: tests/fuzz/<target>/ (read only); inputs the fuzzer adds: build-fuzz/corpus/<target>/;
# findings (crash-*, timeout-*, leak-*, oom-*): fuzz-findings/<target>/. Exit status 1 when any
# target found something. Environment: CMG_JOBS (build jobs, default nproc), CMG_FUZZ_KEEP_GOING=1
# (libFuzzer's fork mode: go on after a finding, for long runs), CMG_FUZZ_BUILD=0 (run the
# targets already built, without configuring and building). docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET="${1:-60}"
shift || true
case "$SECONDS_PER_TARGET" in
  '' | *[!0-9]*) echo "fuzz.sh: seconds per target must be a whole number, got '$SECONDS_PER_TARGET'" >&2; exit 2 ;;
esac

# The fuzzing toolchain is not part of the default install (scripts/install-deps.sh).
missing=()
for p in clang-14 libclang-rt-14-dev libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

DIR=build-fuzz
JOBS="${CMG_JOBS:-$(nproc)}"
GENERATOR=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$DIR/CMakeCache.txt" ]; then GENERATOR=(-G Ninja); fi
if [ "${CMG_FUZZ_BUILD:-1}" != 0 ]; then
  cmake -S . -B "$DIR" "${GENERATOR[@]}" -DCMAKE_CXX_COMPILER=clang++-14 -DCMG_FUZZ=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" >/dev/null
  cmake --build "$DIR" -j "$JOBS"
fi

if [ $# -gt 0 ]; then TARGETS=("$@"); else mapfile -t TARGETS < "$DIR/fuzz_targets.txt"; fi
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan.supp:print_suppressions=0"
FORK=()
if [ "${CMG_FUZZ_KEEP_GOING:-0}" = 1 ]; then
  FORK=(-fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
fi
status=0
rows=()
for t in "${TARGETS[@]}"; do
  [ -n "$t" ] || continue
  exe="$DIR/fuzz/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz.sh: no target '$t' ($exe)" >&2; exit 2; }
  corpus="$DIR/corpus/$t"
  findings="fuzz-findings/$t"
  log="$DIR/logs/$t.log"
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  before=$(find "$findings" -type f | wc -l)
  echo "fuzz.sh: $t for ${SECONDS_PER_TARGET}s (log $log)"
  rc=0
  "$exe" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -print_funcs=0 -artifact_prefix="$findings/" "${dict[@]}" "${FORK[@]}" \
    "$corpus" "tests/fuzz/$t" >"$log" 2>&1 || rc=$?
  found=$(($(find "$findings" -type f | wc -l) - before))
  # The last status line ("#N DONE cov: C ft: F corp: U/S ..."; fork mode: "#N: cov: C ft: F
  # corp: U exec/s R oom/timeout/crash: a/b/c ...") and the final stats (not printed in fork mode).
  last=$(grep -E '^#[0-9]+.*cov: ' "$log" | tail -1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  [ -n "$execs" ] || execs=$(sed -n 's/^#\([0-9]*\).*/\1/p' <<<"$last")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  [ -n "$rate" ] || [ -z "$execs" ] || rate=$((execs / (SECONDS_PER_TARGET > 0 ? SECONDS_PER_TARGET : 1)))
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([^ ]*\).*/\1/p' <<<"$last")
  # Coverage as a share of the instrumented edges ("INFO: Loaded 1 modules (N inline 8-bit
  # counters)"): cmg's libraries and the target; assimp and the other system libraries are not in it.
  edges=$(sed -n 's/^INFO: Loaded 1 modules *(\([0-9]*\) inline.*/\1/p' "$log" | head -1)
  share="?"
  [ -z "$cov" ] || [ -z "$edges" ] || share="$((100 * cov / edges))%"
  crashes=$(sed -n 's/.*oom\/timeout\/crash: \([0-9\/]*\).*/\1/p' <<<"$last")
  if [ -n "$crashes" ] && [ "$crashes" != 0/0/0 ]; then found=$((found > 0 ? found : 1)); fi
  if [ "$rc" -ne 0 ] || [ "$found" -gt 0 ]; then
    status=1
    summary="$found finding(s), exit $rc: $(grep -m1 -E 'ERROR: |==ERROR|runtime error|Test unit written' "$log" || echo 'see log')"
  else
    summary="none"
  fi
  [ -z "$crashes" ] || [ "$crashes" = 0/0/0 ] || summary="$summary (oom/timeout/crash $crashes)"
  rows+=("$(printf '%-12s %6ss %10s %8s %6s %5s %6s %12s  %s' "$t" "$SECONDS_PER_TARGET" "${execs:-?}" "${rate:-?}" "${cov:-?}" "$share" "${ft:-?}" "${corp:-?}" "$summary")")
done
printf '\n%-12s %7s %10s %8s %6s %5s %6s %12s  %s\n' target time execs exec/s cov edges ft corpus findings
printf '%s\n' "${rows[@]}"
[ "$status" -eq 0 ] || echo "fuzz.sh: findings under fuzz-findings/; reproduce with $DIR/fuzz/fuzz_<target> <file>"
exit "$status"
