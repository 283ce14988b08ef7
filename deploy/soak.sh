#!/usr/bin/env bash
# Bounded soak: a mixed workload (every method, bad inputs mixed in) against a fresh imapd on
# the bundled default scene. Usage: deploy/soak.sh [SECONDS (600)] [CONNECTIONS (16)]
# Prints requests per method and outcome, lost replies, and the RSS slope; exit 1 on a crash
# or a lost reply (deploy/soak.py).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
"$ROOT/deploy/setup.sh"
IMAP_BUILD_TYPE=Release "$ROOT/deploy/build.sh" "$BUILD_DIR" >/dev/null
exec python3 "$ROOT/deploy/soak.py" --imapd "$BUILD_DIR/server/imapd" --models-root "$ROOT/deploy/models" \
  --seconds "${1:-600}" --connections "${2:-16}"
