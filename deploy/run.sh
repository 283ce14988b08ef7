#!/usr/bin/env bash
# Set-up + Release build + the main job.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/deploy/setup.sh"
BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
IMAP_BUILD_TYPE=Release "$ROOT/deploy/build.sh" "$BUILD_DIR"
if [ -x "$BUILD_DIR/server/imapd" ]; then
  # Warm roadmaps and self-collision matrices persist in the cache folder between runs.
  exec "$BUILD_DIR/server/imapd" --models-root "$ROOT/deploy/models" \
    --cache-dir "${IMAP_CACHE_DIR:-$BUILD_DIR/cache}" "$@"
else
  exec "$BUILD_DIR/clients/examples/imap_demo" "$@"
fi
