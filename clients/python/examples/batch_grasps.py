#!/usr/bin/env python3
"""A batch over a folder of meshes: GraspPlan for each, the grasp qualities written as CSV.

    python3 batch_grasps.py FOLDER OUT.csv [--host H] [--port P] [--max-grasps N] [--end-effector E]

Every .stl, .obj, .ply, .off and .glb file of FOLDER (sorted by name) is sent inline (object
spec `data` + `format`, so the server needs no access to the folder), several requests in flight
at once on the one connection. OUT.csv has one row per grasp: file, rank (0 = best), total,
epsilon, stability_penalty, candidate; a mesh without grasps gets one row with rank -1 and the
error's code name in `error`. Exit code 0 when every mesh was answered (with grasps or an error
reply), 2 for bad arguments.
"""

import argparse
import base64
import csv
import os
import sys

try:
    import imap
except ImportError:  # not installed: the package next to this folder
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    import imap

FORMATS = {".stl": "stl", ".obj": "obj", ".ply": "ply", ".off": "off", ".glb": "glb"}
COLUMNS = ["file", "rank", "total", "epsilon", "stability_penalty", "candidate", "error"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("out")
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=7070)
    ap.add_argument("--token", default=None)
    ap.add_argument("--max-grasps", type=int, default=5)
    ap.add_argument("--end-effector", default="gripper3")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    if not os.path.isdir(args.folder):
        print(f"batch_grasps: {args.folder} is not a folder", file=sys.stderr)
        return 2
    meshes = sorted(f for f in os.listdir(args.folder) if os.path.splitext(f)[1].lower() in FORMATS)

    with imap.Client(args.host, args.port, token=args.token, timeout=600) as client:
        calls = []
        for name in meshes:  # all sent first: the server plans them concurrently
            with open(os.path.join(args.folder, name), "rb") as f:
                data = base64.b64encode(f.read()).decode("ascii")
            obj = {"data": data, "format": FORMATS[os.path.splitext(name)[1].lower()]}
            calls.append((name, client.start("grasp_plan", object=obj, max_grasps=args.max_grasps,
                                             end_effector=args.end_effector, seed=args.seed)))
        with open(args.out, "w", newline="") as out:
            w = csv.DictWriter(out, fieldnames=COLUMNS)
            w.writeheader()
            for name, call in calls:
                try:
                    plan = call.result(600)
                except imap.RpcError as e:
                    w.writerow({"file": name, "rank": -1, "error": e.name})
                    print(f"{name}: {e.name}: {e.message}")
                    continue
                for rank, g in enumerate(plan.grasps):
                    w.writerow({"file": name, "rank": rank, "total": f"{g.quality.total:.6g}",
                                "epsilon": f"{g.quality.epsilon:.6g}",
                                "stability_penalty": f"{g.quality.stability_penalty:.6g}",
                                "candidate": g.candidate, "error": ""})
                best = plan.grasps[0].quality.total if plan.grasps else float("nan")
                print(f"{name}: {len(plan.grasps)} grasps, best quality {best:.4f}")
    print(f"wrote {args.out} ({len(meshes)} meshes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
