#!/usr/bin/env bash
# The main job: install dependencies, build, and run the built-in demo puzzle.
# Today this loads the demo puzzle, builds its SDF grids and reports start/goal clearance;
# planning, replay and rendering join the chain as they land.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
SCENE="${1:-scenes/ring_on_rod.json}"
OUT="${CMG_DEMO_OUT:-out/demo}"
mkdir -p "$OUT"
./build/cmg inspect "$SCENE"
./build/cmg inspect "$SCENE" --json > "$OUT/inspect.json.tmp" && mv "$OUT/inspect.json.tmp" "$OUT/inspect.json"
echo "demo: report written to $OUT/inspect.json"
