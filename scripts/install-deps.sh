#!/usr/bin/env bash
# Installs every Debian 12 package the project needs. Idempotent: re-running is cheap and safe.
# Must run as root (or with sudo available); packages only, nothing downloaded outside apt.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config ninja-build
  libmujoco-dev libqhull-dev libeigen3-dev libfcl-dev libccd-dev
  libassimp-dev libosmesa6-dev libompl-dev ompl-demos
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  libpng-dev libstb-dev nlohmann-json3-dev libcli11-dev libgtest-dev
  libbenchmark-dev libbullet-extras-dev ffmpeg parallel
  libcgal-dev libgmp-dev libmpfr-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
