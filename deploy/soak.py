#!/usr/bin/env python3
"""Bounded soak test of imapd: a mixed workload (every method, good and bad inputs) over N
connections for a fixed time, against an imapd this script starts on a free loopback port.

Reports requests sent and answered per method and outcome, lost replies (a request whose
reply never came), whether imapd is still alive, and its RSS over time with the least-squares
slope [MB/min]. Exit status 0 only with no crash and no lost reply.

Usage: soak.py --imapd BUILD/server/imapd --models-root DIR [--seconds 600] [--connections 16]
Standard library only.
"""
import argparse
import base64
import json
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time

GOOD = [
    ("Status", {}),
    ("Scenes", {}),
    ("Inspect", {"object": {"shape": "mug"}}),
    ("Inspect", {"object": {"scene_object": "bottle"}}),
    ("GraspPlan", {"object": {"shape": "bottle"}, "max_grasps": 3}),
    ("GraspPlan", {"object": {"scene_object": "glass"}, "robot": "jido", "max_grasps": 2}),
    ("Decompose", {"object": {"shape": "mug"}, "method": "acd", "output": "summary"}),
    ("Decompose", {"object": {"shape": "mug"}, "method": "iad", "output": "summary"}),
    ("PlanPath", {"robot": "jido", "goal": {"base_x": 6.0, "base_y": 1.5}}),
    ("PickPlace", {"robot": "jido", "object": "glass", "place": {"support": "kitchen_table"}}),
    ("HandOver", {"giver": "jido", "receiver": "jido2", "object": "glass"}),
    ("Cancel", {"id": 999999}),
    ("LoadScene", {"file": "default.json"}),  # the start-up scene again: same objects, fresh models
    # Scene edits that leave the scene as it is: a move in place, an object added and removed
    # (a new scene model each time, the roadmaps following it).
    ("UpdateScene", {"edits": [{"op": "move_object", "name": "mug", "pose": {"position": [1.75, 1.85, 0.75]}}]}),
    ("UpdateScene", {"edits": [{"op": "add_object", "name": "soak_cube", "object": {"shape": "cube"},
                                "pose": {"position": [4.0, 2.0, 0.5]}},
                               {"op": "remove_object", "name": "soak_cube"}]}),
    ("PickPlace", {"robot": "jido", "object": "glass", "place": {"support": "kitchen_table"},
                   "world": {"robots": {"jido": {"configuration": {"base_x": 1.0, "base_y": 1.0}}}}}),
]

TETRA_OFF = b"OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"


def bad_requests(rng):
    """Raw request lines a careless or hostile client sends (each must get an error)."""
    cut = TETRA_OFF[: rng.randrange(1, len(TETRA_OFF))]
    flipped = bytearray(TETRA_OFF)
    flipped[rng.randrange(len(flipped))] = rng.randrange(256)
    return [
        ("Inspect", {"object": {"data": base64.b64encode(cut).decode(), "format": "off"}}),
        ("Inspect", {"object": {"data": base64.b64encode(bytes(flipped)).decode(), "format": "off"}}),
        ("GraspPlan", {"object": {"shape": "cube"}, "max_grasp": 3}),
        ("GraspPlan", {"object": {"shape": "cube", "scale": 1.8e19}}),
        ("Inspect", {"object": {"file": "../../etc/passwd"}}),
        ("PlanPath", {"robot": "nobody", "goal": {"base_x": 1.0}}),
        ("PickPlace", {"robot": "jido", "object": "glass", "place": {"support": "kitchen_table", "radius": "x"}}),
        ("Decompose", {"object": {"shape": "mug"}, "lambda": -1}),
        ("LoadScene", {"file": "../../etc/passwd"}),
        ("LoadScene", {"scene": {"name": "default"}}),
        ("Cancel", {"id": {"a": 1}}),
        ("UpdateScene", {"edits": [{"op": "move_objct", "name": "mug"}]}),
        ("UpdateScene", {"edits": [], "if_version": 0}),
        ("UpdateScene", {"edits": [{"op": "remove_object", "name": "nothing"}]}),
        ("UnloadScene", {"name": "nothing"}),
        ("PlanPath", {"robot": "jido", "goal": {"base_x": 3.0}, "world": {"robots": {"jido": {"configuration": {"base_x": 1.5, "base_y": 2.0}}}}}),
    ]


class Tally:
    def __init__(self):
        self.lock = threading.Lock()
        self.sent = 0
        self.answered = 0
        self.lost = 0
        self.outcomes = {}

    def add(self, method, outcome):
        with self.lock:
            self.answered += 1
            key = (method, outcome)
            self.outcomes[key] = self.outcomes.get(key, 0) + 1


def worker(port, until, seed, tally, window):
    rng = random.Random(seed)
    sock = socket.create_connection(("127.0.0.1", port), timeout=180)
    f = sock.makefile("rwb", buffering=0)
    pending = {}
    next_id = 1
    buf = b""
    try:
        while time.time() < until or pending:
            while time.time() < until and len(pending) < window:
                if rng.random() < 0.25:
                    method, params = rng.choice(bad_requests(rng))
                else:
                    method, params = rng.choice(GOOD)
                req = {"jsonrpc": "2.0", "id": next_id, "method": method, "params": params, "timeout_ms": 20000}
                line = json.dumps(req).encode() + b"\n"
                if rng.random() < 0.02:
                    line = b"{not json\n"  # answered with id null
                    pending[None] = pending.get(None, 0) + 1
                else:
                    pending[next_id] = method
                next_id += 1
                sock.sendall(line)
                with tally.lock:
                    tally.sent += 1
            while b"\n" not in buf:
                chunk = sock.recv(1 << 20)
                if not chunk:
                    raise ConnectionError("imapd closed the connection")
                buf += chunk
            line, buf = buf.split(b"\n", 1)
            reply = json.loads(line)
            rid = reply.get("id")
            if rid is None:
                pending[None] -= 1
                if pending[None] == 0:
                    del pending[None]
                tally.add("-", "error %d" % reply["error"]["code"])
                continue
            method = pending.pop(rid)
            outcome = "ok" if "result" in reply else "error %d" % reply["error"]["code"]
            tally.add(method, outcome)
    except Exception as e:  # a lost connection loses what was pending
        with tally.lock:
            tally.lost += sum(v if k is None else 1 for k, v in pending.items())
        print("connection %d: %s" % (seed, e), file=sys.stderr)
    finally:
        sock.close()


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def slope(points):
    n = len(points)
    if n < 2:
        return 0.0
    mt = sum(t for t, _ in points) / n
    mr = sum(r for _, r in points) / n
    den = sum((t - mt) ** 2 for t, _ in points)
    return 0.0 if den == 0 else sum((t - mt) * (r - mr) for t, r in points) / den * 60.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--imapd", required=True)
    ap.add_argument("--models-root", required=True)
    ap.add_argument("--seconds", type=float, default=600)
    ap.add_argument("--connections", type=int, default=16)
    ap.add_argument("--window", type=int, default=4, help="requests in flight per connection")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    proc = subprocess.Popen([args.imapd, "--listen", "127.0.0.1:0", "--models-root", args.models_root,
                             "--log-level", "warn"], stderr=subprocess.PIPE, text=True)
    port = None
    log_tail = []
    while port is None:
        line = proc.stderr.readline()
        if not line:
            sys.exit("soak: imapd exited before listening")
        m = re.search(r"listening on [0-9.]+:([0-9]+)", line)
        if m:
            port = int(m.group(1))
    threading.Thread(target=lambda: [log_tail.append(l) for l in proc.stderr], daemon=True).start()
    start = time.time()
    until = start + args.seconds
    tally = Tally()
    threads = [threading.Thread(target=worker, args=(port, until, args.seed * 1000 + i, tally, args.window))
               for i in range(args.connections)]
    for t in threads:
        t.start()
    samples = []
    while any(t.is_alive() for t in threads):
        if proc.poll() is not None:
            break
        samples.append((time.time() - start, rss_mb(proc.pid)))
        time.sleep(5)
    for t in threads:
        t.join()
    alive = proc.poll() is None
    final_rss = rss_mb(proc.pid) if alive else float("nan")
    if alive:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    print("soak: %.0f s, %d connections, %d requests sent, %d answered, %d lost" %
          (time.time() - start, args.connections, tally.sent, tally.answered, tally.lost))
    for (method, outcome), n in sorted(tally.outcomes.items()):
        print("  %-10s %-12s %d" % (method, outcome, n))
    if samples:
        print("soak: RSS first %.1f MB, max %.1f MB, last %.1f MB, slope %.2f MB/min (after the first minute: %.2f)" %
              (samples[0][1], max(r for _, r in samples), final_rss, slope(samples),
               slope([s for s in samples if s[0] >= 60])))
    print("soak: imapd %s (exit status %s)" % ("alive at the end" if alive else "DIED", proc.returncode))
    if not alive:
        print("".join(log_tail[-30:]), file=sys.stderr)
    sys.exit(0 if alive and tally.lost == 0 else 1)


if __name__ == "__main__":
    main()
