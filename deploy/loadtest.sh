#!/usr/bin/env bash
# Load test with the batch client: requests/s and p50/p99 latency at 1, 8 and 64
# concurrent connections. Inspect on a procedural mug now (GraspPlan once it is offered).
# Usage: deploy/loadtest.sh [--port P] [--requests N] [--method Inspect] [--params JSON]
#   Without --port it starts its own imapd (Release build in $IMAP_BUILD_DIR or build/).
# Environment: IMAP_BUILD_DIR, IMAPD_ARGS (extra imapd flags, e.g. "--workers 4").
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${IMAP_BUILD_DIR:-$ROOT/build}"
PORT=""
N=2000
METHOD=Inspect
PARAMS='{"object":{"shape":"mug"}}'
while [ $# -gt 0 ]; do
  case "$1" in
    --port) PORT="$2"; shift 2 ;;
    --requests) N="$2"; shift 2 ;;
    --method) METHOD="$2"; shift 2 ;;
    --params) PARAMS="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
IMAP="$BUILD_DIR/clients/imap"
[ -x "$IMAP" ] || { echo "build first: $IMAP not found" >&2; exit 2; }
WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() { [ -n "$SERVER_PID" ] && kill "$SERVER_PID" 2>/dev/null; wait 2>/dev/null; rm -rf "$WORK"; }
trap cleanup EXIT
if [ -z "$PORT" ]; then
  # shellcheck disable=SC2086
  "$BUILD_DIR/server/imapd" --listen 127.0.0.1:0 --queue-limit 100000 ${IMAPD_ARGS:-} 2>"$WORK/imapd.log" &
  SERVER_PID=$!
  for _ in $(seq 1 200); do grep -q "listening on" "$WORK/imapd.log" && break; sleep 0.05; done
  PORT="$(grep -o 'listening on [0-9.]*:[0-9]*' "$WORK/imapd.log" | head -1 | sed 's/.*://')"
fi
for _ in $(seq 1 "$N"); do echo "$PARAMS"; done > "$WORK/in.jsonl"
echo "loadtest: $METHOD x $N on 127.0.0.1:$PORT ($(nproc) cores)"
printf "%-12s %10s %10s %10s %8s\n" connections "req/s" "p50_ms" "p99_ms" errors
for C in 1 8 64; do
  "$IMAP" --port "$PORT" batch "$WORK/in.jsonl" --method "$METHOD" --concurrency "$C" --stats \
      >/dev/null 2>"$WORK/stats.txt" || true
  S="$(grep requests= "$WORK/stats.txt" | tail -1)"
  get() { echo "$S" | tr ' ' '\n' | grep "^$1=" | cut -d= -f2; }
  printf "%-12s %10s %10s %10s %8s\n" "$C" "$(get rps)" "$(get p50_ms)" "$(get p99_ms)" "$(get errors)"
done
