#!/usr/bin/env bash
# Configures and builds the project in build/ (Release). Usage: scripts/build.sh [cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${CMG_JOBS:-$(nproc)}"
GENERATOR=()
if command -v ninja >/dev/null 2>&1 && [ ! -f build/CMakeCache.txt ]; then GENERATOR=(-G Ninja); fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${GENERATOR[@]}" "$@"
cmake --build build -j "$JOBS"
