#!/usr/bin/env bash
# Builds (Release) and runs every Google Benchmark; writes one JSON file.
# Usage: deploy/bench.sh [OUT.json] [extra benchmark flags...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
OUT="${1:-$ROOT/build/bench.json}"
shift || true
IMAP_BUILD_TYPE=Release "$ROOT/deploy/build.sh" "$BUILD_DIR" >/dev/null
"$BUILD_DIR/tests/bench/imap_bench" --benchmark_out="$OUT" --benchmark_out_format=json "$@"
echo "bench: results in $OUT"
