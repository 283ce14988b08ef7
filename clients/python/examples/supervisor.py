#!/usr/bin/env python3
"""A supervisor loop: PickPlace -> apply final_world -> next task.

Each task is planned from where the previous one ended: the task's `final_world` (every robot's
configuration, every object's pose, what is held) is applied to the server's scene with
UpdateScene `set_world` (guarded by `if_version`, so a concurrent edit is noticed as -32014), and
the next PickPlace starts there. A real supervisor would execute the motions between the two.

    python3 supervisor.py [--host H] [--port P] [--token T] [TASK ...]

TASK is ROBOT:OBJECT:SUPPORT (default: the bundled default scene's jido moving the glass to the
kitchen table, then back to the living table). Prints one line per task; exit code 0 when every
task was planned, 1 when one failed (its error printed).
"""

import argparse
import os
import sys

try:
    import imap
except ImportError:  # not installed: the package next to this folder
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    import imap

DEFAULT_TASKS = ["jido:glass:kitchen_table", "jido:glass:living_table"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=7070)
    ap.add_argument("--token", default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("tasks", nargs="*", default=DEFAULT_TASKS, metavar="ROBOT:OBJECT:SUPPORT")
    args = ap.parse_args()

    with imap.Client(args.host, args.port, token=args.token, timeout=300) as client:
        version = client.scenes().scene_version
        for n, task in enumerate(args.tasks, 1):
            robot, obj, support = task.split(":")
            try:
                plan = client.pick_place(robot=robot, object=obj, place={"support": support},
                                         planner="rrt_connect", seed=args.seed)
            except imap.RpcError as e:
                print(f"task {n} {task}: failed: {e.name} ({e.code}): {e.message}")
                return 1
            kinds = " ".join(m.type for m in plan.motions)
            p = plan.final_object_pose.position
            print(f"task {n} {task}: {len(plan.motions)} motions ({kinds}); {obj} ends on {plan.final_support} "
                  f"at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}); planned in {plan.duration_ms():.0f} ms")
            # ... execute plan.motions on the robot here ...
            update = client.update_scene(edits=[{"op": "set_world", "world": plan.final_world}],
                                         if_version=version)
            version = update.version
            print(f"task {n}: world applied, scene {update.scene} at version {version}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
