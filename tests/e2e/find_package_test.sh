#!/usr/bin/env bash
# Installs the client package (component imap_client) into a temporary prefix, builds
# clients/examples stand-alone against it with find_package(imap), and runs imap_demo (the
# synchronous API) and imap_deadline (async_decompose with a progress callback, cancel from
# another thread) against a live imapd. Usage: find_package_test.sh BUILD_DIR SOURCE_DIR IMAPD
set -euo pipefail
BUILD="$1"; SRC="$2"; IMAPD="$3"
WORK="$(mktemp -d)"
SERVER=""
cleanup() { [ -n "$SERVER" ] && kill "$SERVER" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$WORK"; }
trap cleanup EXIT
cmake --install "$BUILD" --prefix "$WORK/prefix" --component imap_client >/dev/null
GEN=(); command -v ninja >/dev/null && GEN=(-G Ninja)
cmake -S "$SRC/clients/examples" -B "$WORK/build" "${GEN[@]}" -DCMAKE_PREFIX_PATH="$WORK/prefix" \
      -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$WORK/build" >/dev/null
"$IMAPD" --listen 127.0.0.1:0 --workers 1 2>"$WORK/imapd.log" &
SERVER=$!
for _ in $(seq 1 200); do grep -q "listening on" "$WORK/imapd.log" && break; sleep 0.05; done
PORT="$(grep -o 'listening on [0-9.]*:[0-9]*' "$WORK/imapd.log" | head -1 | sed 's/.*://')"
OUT="$("$WORK/build/imap_demo" 127.0.0.1 "$PORT")"
echo "$OUT"
echo "$OUT" | grep -q "connected to imapd 0.1.0 (imap/1)"
echo "$OUT" | grep -q "mug: .* closed 1, genus 1"
OUT="$("$WORK/build/imap_deadline" 300 127.0.0.1 "$PORT")"
echo "$OUT" | tail -2
echo "$OUT" | grep -q "^progress [a-z]* [0-9.]* "
echo "$OUT" | grep -q "^cancelled after [0-9]* ms"
echo "find_package(imap): OK"
