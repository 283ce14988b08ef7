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
# balance source: one client host, one replica (its scene edits are there).
[ $((A * B)) -eq 0 ] && [ $((A + B)) -eq 200 ] || { echo "FAIL: one client host was served by both replicas"; exit 1; }

# Client hosts are spread over the replicas (loopback addresses 127.0.0.2..17 as 16 hosts);
# two replicas answer a self-contained request (complete world, seed) bit for bit alike, and
# scene edits stay in the replica that made them.
python3 - "$FRONT" "$P1" "$P2" "$WORK/a.log" "$WORK/b.log" <<'PY'
import json, socket, sys, time
front, p1, p2 = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
def connect(port, source="127.0.0.1"):
    s = socket.socket(); s.bind((source, 0)); s.connect(("127.0.0.1", port)); return s.makefile("rwb")
def call(f, method, params, i=1):
    f.write((json.dumps({"jsonrpc": "2.0", "id": i, "method": method, "params": params}) + "\n").encode()); f.flush()
    return json.loads(f.readline())
before = [open(p).read().count("method=Scenes") for p in sys.argv[4:6]]
for h in range(2, 18):
    f = connect(front, "127.0.0.%d" % h)
    assert "result" in call(f, "Scenes", {}), h
    f.close()
time.sleep(0.5)
after = [open(p).read().count("method=Scenes") for p in sys.argv[4:6]]
served = [a - b for a, b in zip(after, before)]
print("16 client hosts: replica a served %d, replica b %d" % tuple(served))
assert sum(served) == 16 and min(served) > 0, served
a, b = connect(p1), connect(p2)
task = {"robot": "jido", "object": "glass", "place": {"support": "kitchen_table"}, "planner": "rrt_connect", "seed": 7}
first = [call(f, "PickPlace", task)["result"] for f in (a, b)]
world = first[0]["final_world"]
back = dict(task, place={"support": "living_table"}, world=world)
second = [call(f, "PickPlace", back, 2)["result"] for f in (a, b)]
for r in first + second: r.pop("stats"); [t.pop("duration_ms") for t in r["trace"]]
assert first[0] == first[1], "replicas disagree on the first plan"
assert second[0] == second[1], "replicas disagree on the plan from a complete world"
assert second[0]["motions"][0]["waypoints"][0] == first[0]["motions"][-1]["waypoints"][-1]
edit = call(a, "UpdateScene", {"edits": [{"op": "set_world", "world": world}]}, 3)["result"]
assert edit["version"] == 2, edit
assert call(b, "Scenes", {}, 3)["result"]["scenes"][0]["version"] == 1
print("haproxy: replicas agree bit for bit on a complete world; edits stay per replica")
PY

# One replica goes away: the proxy keeps serving through the other.
kill -TERM "$P1_PID"
sleep 2.5
"$IMAP" --port "$FRONT" batch "$WORK/in.jsonl" --method Inspect --concurrency 4 > /dev/null
echo "haproxy: OK"
