#!/usr/bin/env bash
# The main job: install dependencies, build, and run the built-in demo puzzle:
# inspect it, plan a path with CMG-RRT (re-validated densely), then replay and render it when
# those commands are built.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
SCENE="${1:-scenes/ring_on_rod.json}"
OUT="${CMG_DEMO_OUT:-out/demo}"
mkdir -p "$OUT"
./build/cmg inspect "$SCENE"
./build/cmg inspect "$SCENE" --json > "$OUT/inspect.json.tmp" && mv "$OUT/inspect.json.tmp" "$OUT/inspect.json"
./build/cmg plan "$SCENE" --time-limit 300 --seed 1 --out "$OUT"
NAME="$(basename "$SCENE" .json)"
PATH_FILE="$OUT/$NAME.path"
if ./build/cmg --help | grep -q "replay"; then
  ./build/cmg replay "$PATH_FILE" --report "$OUT/replay.json"
fi
if ./build/cmg --help | grep -q "render"; then
  ./build/cmg render "$PATH_FILE" --strip "$OUT/strip.png"
fi
echo "demo: outputs in $OUT"
