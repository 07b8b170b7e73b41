#!/usr/bin/env bash
# Edge coverage of cmg's own code reached by each fuzz target's corpus (what scripts/fuzz.sh
# grew, plus the seeds): replays the corpus once with libFuzzer's -print_coverage=1 and sums, per
# source file of the repository (the harness in fuzz/ excluded), the covered and instrumented
# edges of the functions libFuzzer reports, and the same over the functions entered at least once
# (which leaves out code the target cannot reach, such as writers). Files none of whose functions
# ran are not listed by libFuzzer and so are not counted. Usage: scripts/fuzz-coverage.sh [target...] (default: all
# built). Needs build-fuzz/ from scripts/fuzz.sh. docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
DIR=build-fuzz
[ -f "$DIR/fuzz_targets.txt" ] || { echo "fuzz-coverage.sh: build the targets first (scripts/fuzz.sh 0)" >&2; exit 2; }
if [ $# -gt 0 ]; then TARGETS=("$@"); else mapfile -t TARGETS < "$DIR/fuzz_targets.txt"; fi
export ASAN_OPTIONS="detect_leaks=0"
root="$PWD/"
printf '%-12s %8s %16s %16s  %s\n' target inputs "edges (cmg code)" "in reached funcs" "files, most edges first: covered/instrumented"
for t in "${TARGETS[@]}"; do
  [ -n "$t" ] || continue
  exe="$DIR/fuzz/fuzz_$t"
  [ -x "$exe" ] || { echo "fuzz-coverage.sh: no target '$t' ($exe)" >&2; exit 2; }
  dirs=("tests/fuzz/$t")
  [ -d "$DIR/corpus/$t" ] && dirs=("$DIR/corpus/$t" "${dirs[@]}")
  inputs=$(find "${dirs[@]}" -type f | wc -l)
  log="$DIR/logs/$t.coverage.log"
  mkdir -p "$(dirname "$log")"
  "$exe" -runs=0 -print_coverage=1 -timeout=10 -rss_limit_mb=2048 "${dirs[@]}" >"$log" 2>&1 || true
  # "COVERED_FUNC: hits: H edges: C/N name file:line" (and UNCOVERED_FUNC with 0/N).
  awk -v root="$root" '
    /^(UN)?COVERED_FUNC: / {
      split($5, e, "/"); file = $NF; sub(/:[0-9]+$/, "", file)
      if (index(file, root) != 1) next
      file = substr(file, length(root) + 1)
      if (file ~ /^fuzz\//) next
      cov[file] += e[1]; all[file] += e[2]; C += e[1]; N += e[2]
      if ($1 == "COVERED_FUNC:") { RC += e[1]; RN += e[2] }
    }
    END {
      n = 0
      for (f in all) order[++n] = f
      for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j)
        if (all[order[j]] > all[order[i]]) { s = order[i]; order[i] = order[j]; order[j] = s }
      line = ""
      for (i = 1; i <= n && i <= 4; ++i)
        line = line sprintf("%s%s %d/%d", i > 1 ? ", " : "", order[i], cov[order[i]], all[order[i]])
      printf "%d/%d (%d%%)\t%d/%d (%d%%)\t%s\n", C, N, N ? 100 * C / N : 0, RC, RN, RN ? 100 * RC / RN : 0, line
    }' "$log" | while IFS=$'\t' read -r edges reached files; do
    printf '%-12s %8s %16s %16s  %s\n' "$t" "$inputs" "$edges" "$reached" "$files"
  done
done
