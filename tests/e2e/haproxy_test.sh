#!/usr/bin/env bash
# Two imapd replicas behind HAProxy (TCP mode) on loopback; `imap batch` through the proxy.
# Usage: haproxy_test.sh IMAPD IMAP HAPROXY_CFG_TEMPLATE. Exit 77 (skipped) without haproxy.
set -euo pipefail
IMAPD="$1"; IMAP="$2"; TEMPLATE="$3"
if ! command -v haproxy >/dev/null 2>&1; then
  echo "haproxy not installed (deploy/setup.sh installs it): skipping"
  exit 77
fi
WORK="$(mktemp -d)"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT

start_replica() {  # $1 = name; the port goes to $WORK/$1.port
  "$IMAPD" --listen 127.0.0.1:0 --workers 1 >/dev/null 2>"$WORK/$1.log" &
  PIDS+=($!)
  for _ in $(seq 1 200); do
    if grep -q "listening on" "$WORK/$1.log"; then
      grep -o "listening on [0-9.]*:[0-9]*" "$WORK/$1.log" | head -1 | sed 's/.*://' > "$WORK/$1.port"
      return 0
    fi
    sleep 0.05
  done
  echo "replica $1 did not start" >&2; cat "$WORK/$1.log" >&2; return 1
}
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

start_replica a; P1="$(cat "$WORK/a.port")"; P1_PID="${PIDS[-1]}"
start_replica b; P2="$(cat "$WORK/b.port")"
FRONT="$(free_port)"
# The shipped config with the loopback addresses of this test.
sed -e "s/^\(\s*bind\s\+\).*:7070/\1127.0.0.1:$FRONT/" \
    -e "s/^\(\s*server\s\+imapd1\s\+\)\S\+/\1127.0.0.1:$P1/" \
    -e "s/^\(\s*server\s\+imapd2\s\+\)\S\+/\1127.0.0.1:$P2/" \
    -e "/^\s*server\s\+imapd[3-9]/d" \
    -e "/^\s*log\s/d" -e "/^\s*stats socket/d" -e "/^\s*\(user\|group\|chroot\|daemon\)\b/d" \
    "$TEMPLATE" > "$WORK/haproxy.cfg"
haproxy -c -f "$WORK/haproxy.cfg" >/dev/null
haproxy -db -f "$WORK/haproxy.cfg" >"$WORK/haproxy.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 1 100); do
  "$IMAP" --port "$FRONT" --connect-timeout-ms 200 status >/dev/null 2>&1 && break
  sleep 0.1
done

# 200 requests over 8 connections: all answered, in order, correct.
for i in $(seq 1 200); do echo "{\"object\":{\"shape\":\"cube\",\"params\":{\"side\":$i}}}"; done > "$WORK/in.jsonl"
"$IMAP" --port "$FRONT" batch "$WORK/in.jsonl" --method Inspect --concurrency 8 --stats > "$WORK/out.jsonl"
python3 - "$WORK/out.jsonl" <<'PY'
import json, sys
lines = [json.loads(l) for l in open(sys.argv[1])]
assert len(lines) == 200, len(lines)
for i, l in enumerate(lines, 1):
    v = l["result"]["volume"]
    assert abs(v - i**3) <= 1e-9 * i**3, (i, l)
print("haproxy: 200/200 correct")
PY
A=$(grep -c "method=Inspect" "$WORK/a.log" || true)
B=$(grep -c "method=Inspect" "$WORK/b.log" || true)
echo "replica a served $A, replica b served $B"
[ "$A" -gt 0 ] && [ "$B" -gt 0 ] || { echo "FAIL: load was not spread over both replicas"; exit 1; }

# One replica goes away: the proxy keeps serving through the other.
kill -TERM "$P1_PID"
sleep 2.5
"$IMAP" --port "$FRONT" batch "$WORK/in.jsonl" --method Inspect --concurrency 4 > /dev/null
echo "haproxy: OK"
