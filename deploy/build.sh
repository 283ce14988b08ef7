#!/usr/bin/env bash
# Configures and builds IMAP. Usage: deploy/build.sh [BUILD_DIR] [extra cmake args...]
# Environment: IMAP_BUILD_TYPE (default Release), IMAP_SANITIZE=1 for ASan+UBSan.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${1:-$ROOT/build}"
shift || true
ARGS=(-DCMAKE_BUILD_TYPE="${IMAP_BUILD_TYPE:-Release}")
if [ "${IMAP_SANITIZE:-0}" = "1" ]; then ARGS+=(-DIMAP_SANITIZE=ON); fi
GEN=()
if command -v ninja >/dev/null 2>&1 && [ ! -f "$BUILD_DIR/Makefile" ]; then GEN=(-G Ninja); fi
cmake -S "$ROOT" -B "$BUILD_DIR" "${GEN[@]}" "${ARGS[@]}" "$@"
cmake --build "$BUILD_DIR" -j "$(nproc)"
