#!/usr/bin/env bash
# Configures and builds IMAP.
#   deploy/build.sh [BUILD_DIR] [extra cmake args...] [--target TARGET...]
# Everything before --target goes to the configure step; the names after it are the targets
# built (default: all). Environment: IMAP_BUILD_TYPE (default Release), IMAP_SANITIZE=1 for
# ASan+UBSan.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${1:-$ROOT/build}"
shift || true
ARGS=(-DCMAKE_BUILD_TYPE="${IMAP_BUILD_TYPE:-Release}")
if [ "${IMAP_SANITIZE:-0}" = "1" ]; then ARGS+=(-DIMAP_SANITIZE=ON); fi
TARGETS=()
while [ $# -gt 0 ]; do
  if [ "$1" = "--target" ]; then
    shift
    TARGETS=("$@")
    break
  fi
  ARGS+=("$1")
  shift
done
GEN=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$BUILD_DIR/Makefile" ]; then GEN=(-G Ninja); fi
cmake -S "$ROOT" -B "$BUILD_DIR" "${GEN[@]}" "${ARGS[@]}"
if [ ${#TARGETS[@]} -gt 0 ]; then
  cmake --build "$BUILD_DIR" -j "$(nproc)" --target "${TARGETS[@]}"
else
  cmake --build "$BUILD_DIR" -j "$(nproc)"
fi
