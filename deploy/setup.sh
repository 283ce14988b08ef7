#!/usr/bin/env bash
# Installs the Debian 12 packages IMAP needs to build and test. Idempotent:
# when every package is present it does nothing (no apt-get update).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git ccache
  libeigen3-dev
  libfcl-dev libccd-dev
  libompl-dev
  libassimp-dev
  libcgal-dev libgmp-dev libmpfr-dev
  liburdfdom-dev liburdfdom-headers-dev
  libboost-dev libboost-system-dev libboost-filesystem-dev libboost-serialization-dev libboost-program-options-dev
  nlohmann-json3-dev
  libqhull-dev
  libembree-dev libtbb-dev
  libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  haproxy
  python3 python3-pip python3-setuptools python3-wheel python3-venv
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
