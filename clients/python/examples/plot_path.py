#!/usr/bin/env python3
"""Plots a path of PlanPath: the base's track in the plane and every joint over the waypoints.

    python3 plot_path.py [--host H] [--port P] [--robot jido] [--goal base_x=6.0,base_y=1.5] [--out path.png]

A PlanPath result is a path, not a timed trajectory: waypoints (full configurations) joined by
straight, collision-checked local paths; the plot's x axis is the path length so far (m + rad).
Needs matplotlib for the plot (and uses numpy when present); without matplotlib it prints the
waypoints' summary, says the plot is skipped and exits 0.
"""

import argparse
import math
import os
import sys

try:
    import imap
except ImportError:  # not installed: the package next to this folder
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    import imap


def parse_goal(text: str) -> dict:
    goal = {}
    for item in text.split(","):
        joint, _, value = item.partition("=")
        goal[joint.strip()] = float(value)
    return goal


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=7070)
    ap.add_argument("--token", default=None)
    ap.add_argument("--robot", default="jido")
    ap.add_argument("--goal", default="base_x=6.0,base_y=1.5", help="JOINT=VALUE,...")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="path.png")
    args = ap.parse_args()

    with imap.Client(args.host, args.port, token=args.token, timeout=300) as client:
        path = client.plan_path(robot=args.robot, goal=parse_goal(args.goal), planner="rrt_connect", seed=args.seed)
    print(f"{path.robot}: {len(path.waypoints)} waypoints, length {path.length:.3f} (solved by {path.solved_by})")

    # Distance along the path at each waypoint (the configuration metric's segments, approximated
    # by the Euclidean norm of the joint differences).
    s = [0.0]
    for a, b in zip(path.waypoints, path.waypoints[1:]):
        s.append(s[-1] + math.sqrt(sum((y - x) ** 2 for x, y in zip(a, b))))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: skipping the plot")
        return 0

    rows = path.waypoints_array() if imap.HAVE_NUMPY else path.waypoints
    fig, (ax_xy, ax_q) = plt.subplots(1, 2, figsize=(11, 4.5))
    if "base_x" in path.joint_names and "base_y" in path.joint_names:
        ix, iy = path.joint_names.index("base_x"), path.joint_names.index("base_y")
        ax_xy.plot([w[ix] for w in rows], [w[iy] for w in rows], "o-")
        ax_xy.set_xlabel("base_x [m]")
        ax_xy.set_ylabel("base_y [m]")
        ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_title(f"{path.robot}: base track")
    for j, name in enumerate(path.joint_names):
        ax_q.plot(s, [w[j] for w in rows], ".-", label=name)
    ax_q.set_xlabel("path length so far")
    ax_q.set_ylabel("joint value [m or rad]")
    ax_q.legend(fontsize="small", ncol=2)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
