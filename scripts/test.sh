#!/usr/bin/env bash
# Installs dependencies, builds (Release) and runs the whole test suite with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
# Tests use their own cache folder so a developer's cache never hides a build bug.
export CMG_CACHE_DIR="$PWD/build/test-cache"
ctest --test-dir build --output-on-failure -j "${CMG_JOBS:-$(nproc)}" --timeout 900
