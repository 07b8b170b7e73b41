#!/usr/bin/env bash
# Installs every Debian 12 package the project needs. Idempotent: re-running is cheap and safe.
# Must run as root (or with sudo available); Debian packages from apt, and the viewer's two npm
# packages (versions pinned by viewer/package-lock.json) from the npm registry.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config ninja-build
  libmujoco-dev libqhull-dev libeigen3-dev libfcl-dev libccd-dev
  libassimp-dev libosmesa6-dev libompl-dev ompl-demos
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libpng-dev libstb-dev nlohmann-json3-dev libcli11-dev libgtest-dev
  libbenchmark-dev libbullet-extras-dev ffmpeg parallel
  libcgal-dev libgmp-dev libmpfr-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
  chromium esbuild
)
# Node.js and npm for the viewer: Debian's, unless node and npm are already there (another build
# of Node, e.g. nodesource's, bundles npm and conflicts with Debian's npm package).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then PACKAGES+=(nodejs npm); fi
# Opt-in (`install-deps.sh --slurm`): the Slurm daemons and munge for the one-node cluster of
# tests/slurm/slurm_array_test.sh (docs/bench.md, "Slurm job array"); not needed to build or test.
for arg in "$@"; do
  if [ "$arg" = --slurm ]; then PACKAGES+=(slurmctld slurmd munge); fi
done

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# `cmg view` inlines three.js, and its browser test drives chromium with playwright-core: both
# from npm, pinned by viewer/package-lock.json. `npm ci` runs only when an installed package's
# version is not the lock file's.
VIEWER="$(cd "$(dirname "$0")/../viewer" && pwd)"
if ! node -e '
  const lock = require(process.argv[1] + "/package-lock.json").packages;
  for (const [where, p] of Object.entries(lock)) {
    if (!where) continue;
    try { if (require(process.argv[1] + "/" + where + "/package.json").version !== p.version) process.exit(1); }
    catch (e) { process.exit(1); }
  }' "$VIEWER"; then
  echo "install-deps: npm ci in $VIEWER"
  (cd "$VIEWER" && npm ci --no-audit --no-fund)
else
  echo "install-deps: viewer/node_modules matches viewer/package-lock.json"
fi

# The page inlines only the part of three.js it uses: viewer/three-imports.js bundled by Debian's
# esbuild (tree-shaken and minified: 0.55 MB of three's 2.1 MB, docs/viewer.md) into
# viewer/build/three.bundle.js; rebuilt when missing or older than the entry, the lock file or
# the installed three.
BUNDLE="$VIEWER/build/three.bundle.js"
if [ ! -f "$BUNDLE" ] || [ "$VIEWER/three-imports.js" -nt "$BUNDLE" ] ||
   [ "$VIEWER/package-lock.json" -nt "$BUNDLE" ] ||
   [ "$VIEWER/node_modules/three/package.json" -nt "$BUNDLE" ]; then
  echo "install-deps: bundling three.js into $BUNDLE"
  mkdir -p "$VIEWER/build"
  esbuild "$VIEWER/three-imports.js" --bundle --format=esm --minify --target=es2020 \
    --legal-comments=eof --log-level=warning --outfile="$BUNDLE.tmp"
  mv "$BUNDLE.tmp" "$BUNDLE"
else
  echo "install-deps: $BUNDLE is current"
fi
