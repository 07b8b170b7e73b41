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
# Plan with CMG-RRT, prove the path (MuJoCo replay + FCL cross-check), render a frame strip.
./build/cmg plan "$SCENE" --time-limit 300 --seed 1 --out "$OUT" --verify --render
# The self-contained 3-D viewer page of each path (docs/viewer.md).
for path in "$OUT"/*.path; do ./build/cmg view "$path"; done
echo "demo: outputs in $OUT (path, report, replay report, strip PNG, viewer HTML)"
