#!/usr/bin/env bash
# Set-up + build + the whole test suite through ctest.
# IMAP_SANITIZE=1 deploy/test.sh runs it under AddressSanitizer + UBSan (build-asan/).
# IMAP_SANITIZER_SUBSET=1 (CI sets it) first builds and runs the protocol, server, geometry
# (mesh loaders) and fuzz-corpus replay tests under ASan + UBSan (build-asan-subset/).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/deploy/setup.sh"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
if [ "${IMAP_SANITIZER_SUBSET:-0}" = "1" ] && [ "${IMAP_SANITIZE:-0}" != "1" ]; then
  SUB="${IMAP_SUBSET_BUILD_DIR:-$ROOT/build-asan-subset}"
  IMAP_SANITIZE=1 IMAP_BUILD_TYPE=RelWithDebInfo "$ROOT/deploy/build.sh" "$SUB" -DIMAP_BUILD_BENCHMARKS=OFF \
    --target imap_protocol_tests imap_server_tests imap_geometry_tests \
    $(cd "$ROOT/tests/fuzz" && ls fuzz_*.cpp | sed 's/^fuzz_\(.*\)\.cpp$/\1/' | grep -v '^mesh$' |
      sed 's/^/imap_fuzz_replay_/') \
    imap_fuzz_replay_mesh_stl imap_fuzz_replay_mesh_obj imap_fuzz_replay_mesh_ply imap_fuzz_replay_mesh_off \
    imap_fuzz_replay_mesh_glb imap_fuzz_replay_mesh_dae
  echo "== sanitizer subset (ASan + UBSan): protocol, server, geometry, fuzz replays"
  for t in imap_protocol_tests imap_server_tests imap_geometry_tests; do
    (cd "$SUB" && IMAP_SOURCE_DIR="$ROOT" "./tests/$t" --gtest_brief=1)
  done
  (cd "$SUB" && ctest --output-on-failure -L fuzz --timeout 600)
fi
if [ "${IMAP_SANITIZE:-0}" = "1" ]; then
  BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build-asan}"
  export IMAP_BUILD_TYPE="${IMAP_BUILD_TYPE:-RelWithDebInfo}"
else
  BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
fi
"$ROOT/deploy/build.sh" "$BUILD_DIR"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" --timeout 600
