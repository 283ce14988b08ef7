#!/usr/bin/env bash
# Builds and runs one libFuzzer target (tests/fuzz/fuzz_<target>.cpp).
#   deploy/fuzz.sh TARGET SECONDS [libFuzzer flags...]
#   deploy/fuzz.sh list
#   deploy/fuzz.sh build          (builds every target, runs none)
# Targets: framing wire_types mesh_stl mesh_obj mesh_ply mesh_off mesh_glb mesh_dae scene urdf
#          sidecar roadmap_cache methods
# Build: build-fuzz/ (clang, -DIMAP_FUZZ=ON: ASan + UBSan + coverage; IMAP_FUZZ_BUILD_DIR
# overrides). The run starts from the checked-in seeds (tests/fuzz/corpus/TARGET) and keeps
# what it finds in build-fuzz/corpus/TARGET; a crash, leak, timeout (> 10 s per input) or
# RSS over 2 GiB is written to build-fuzz/findings/TARGET/ and ends the run with status 1.
# IMAP_FUZZ_MERGE=1 merges the new inputs, minimised, back into tests/fuzz/corpus/TARGET
# (they are then replayed by ctest: fuzz.replay.TARGET).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGETS=(framing wire_types mesh_stl mesh_obj mesh_ply mesh_off mesh_glb mesh_dae scene urdf sidecar roadmap_cache methods)
if [ "${1:-}" = "list" ]; then printf '%s\n' "${TARGETS[@]}"; exit 0; fi
if [ $# -lt 2 ] && [ "${1:-}" != "build" ]; then
  echo "usage: deploy/fuzz.sh TARGET SECONDS [libFuzzer flags...] | deploy/fuzz.sh list | deploy/fuzz.sh build" >&2
  exit 2
fi
TARGET="$1"
SECONDS_TO_RUN="${2:-0}"
if [ $# -ge 2 ]; then shift 2; else shift $#; fi
if [ "$TARGET" != "build" ] && [[ ! " ${TARGETS[*]} " =~ " ${TARGET} " ]]; then
  echo "fuzz: unknown target '$TARGET' (deploy/fuzz.sh list)" >&2
  exit 2
fi
"$ROOT/deploy/setup.sh"
if ! command -v clang++ >/dev/null 2>&1 || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  echo "fuzz: installing clang and libFuzzer"
  SUDO=""; if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends clang libclang-rt-dev
fi
BUILD_DIR="${IMAP_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DIMAP_FUZZ=ON -DIMAP_WERROR=OFF -DIMAP_BUILD_BENCHMARKS=OFF
fi
if [ "$TARGET" = "build" ]; then
  cmake --build "$BUILD_DIR" -j "$(nproc)" --target "${TARGETS[@]/#/imap_fuzz_}"
  exit 0
fi
cmake --build "$BUILD_DIR" --target "imap_fuzz_$TARGET" -j "$(nproc)"
SEEDS="$ROOT/tests/fuzz/corpus/$TARGET"
WORK="$BUILD_DIR/corpus/$TARGET"
FINDINGS="$BUILD_DIR/findings/$TARGET"
mkdir -p "$WORK" "$FINDINGS"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}"
# Known leaks of the libraries under test (urdfdom's, documented in the file).
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/fuzz/lsan.supp}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
"$BUILD_DIR/tests/fuzz/imap_fuzz_$TARGET" -max_total_time="$SECONDS_TO_RUN" -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -print_final_stats=1 -artifact_prefix="$FINDINGS/" "$@" "$WORK" "$SEEDS" || status=$?
if [ "${IMAP_FUZZ_MERGE:-0}" = "1" ]; then
  "$BUILD_DIR/tests/fuzz/imap_fuzz_$TARGET" -merge=1 -timeout=10 -rss_limit_mb=2048 "$SEEDS" "$WORK"
fi
echo "fuzz: $TARGET finished with status $status; findings in $FINDINGS ($(ls "$FINDINGS" | wc -l) files)"
exit $status
