#!/usr/bin/env bash
# Set-up + build + the whole test suite through ctest.
# IMAP_SANITIZE=1 deploy/test.sh runs it under AddressSanitizer + UBSan (build-asan/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/deploy/setup.sh"
if [ "${IMAP_SANITIZE:-0}" = "1" ]; then
  BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build-asan}"
  export IMAP_BUILD_TYPE="${IMAP_BUILD_TYPE:-RelWithDebInfo}"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
else
  BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
fi
"$ROOT/deploy/build.sh" "$BUILD_DIR"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --timeout 600
