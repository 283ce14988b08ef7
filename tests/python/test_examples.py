"""The examples of clients/python/examples run against a live imapd and do what they say."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

from imapd_process import PACKAGE_DIR, Imapd, ImapdSuite

EXAMPLES = PACKAGE_DIR / "examples"

# A closed tetrahedron (OBJ) and a cube (ASCII STL), 10 cm.
TETRAHEDRON_OBJ = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def cube_stl(side: float) -> str:
    v = [(x * side, y * side, z * side) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    out = ["solid cube"]
    for a, b, c, d in quads:
        for tri in ((a, b, c), (a, c, d)):
            out.append("facet normal 0 0 0\nouter loop")
            out += [f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in tri]
            out.append("endloop\nendfacet")
    out.append("endsolid cube")
    return "\n".join(out) + "\n"


class ExamplesTest(ImapdSuite, unittest.TestCase):
    def run_example(self, name: str, *args: str) -> subprocess.CompletedProcess:
        env = dict(os.environ, PYTHONPATH=str(PACKAGE_DIR), PYTHONDONTWRITEBYTECODE="1")
        r = subprocess.run([sys.executable, str(EXAMPLES / name), "--port", str(self.server.port), *args],
                           capture_output=True, text=True, timeout=300, env=env)
        return r

    def test_the_supervisor_plans_each_task_from_where_the_last_one_ended(self) -> None:
        # Its own server: the supervisor edits the scene.
        with Imapd() as server:
            env = dict(os.environ, PYTHONPATH=str(PACKAGE_DIR), PYTHONDONTWRITEBYTECODE="1")
            r = subprocess.run([sys.executable, str(EXAMPLES / "supervisor.py"), "--port", str(server.port)],
                               capture_output=True, text=True, timeout=300, env=env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        lines = r.stdout.splitlines()
        self.assertRegex(lines[0], r"^task 1 jido:glass:kitchen_table: 7 motions .* glass ends on kitchen_table")
        self.assertEqual(lines[1], "task 1: world applied, scene default at version 2")
        self.assertRegex(lines[2], r"^task 2 jido:glass:living_table: 7 motions .* glass ends on living_table")
        self.assertEqual(lines[3], "task 2: world applied, scene default at version 3")

    def test_the_supervisor_reports_a_failed_task_with_exit_code_1(self) -> None:
        r = self.run_example("supervisor.py", "jido:unicorn:kitchen_table")
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("task 1 jido:unicorn:kitchen_table: failed: not_found (-32007)", r.stdout)

    def test_the_batch_writes_a_csv_row_per_grasp_and_one_per_failed_mesh(self) -> None:
        with tempfile.TemporaryDirectory() as d:
            folder = Path(d) / "meshes"
            folder.mkdir()
            (folder / "a_tetrahedron.obj").write_text(TETRAHEDRON_OBJ)
            (folder / "b_cube.stl").write_text(cube_stl(0.05))
            (folder / "c_empty.stl").write_text("solid empty\nendsolid empty\n")
            (folder / "notes.txt").write_text("not a mesh")
            out = Path(d) / "grasps.csv"
            r = self.run_example("batch_grasps.py", str(folder), str(out), "--max-grasps", "3")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(out, newline="") as f:
                rows = list(csv.DictReader(f))
        by_file: dict = {}
        for row in rows:
            by_file.setdefault(row["file"], []).append(row)
        self.assertEqual(sorted(by_file), ["a_tetrahedron.obj", "b_cube.stl", "c_empty.stl"])
        for name in ("a_tetrahedron.obj", "b_cube.stl"):
            ranks = [int(x["rank"]) for x in by_file[name]]
            self.assertEqual(ranks, list(range(len(ranks))))
            self.assertGreaterEqual(len(ranks), 1)
            totals = [float(x["total"]) for x in by_file[name]]
            self.assertEqual(totals, sorted(totals, reverse=True))
            self.assertGreater(totals[0], 0.0)
        self.assertEqual([(x["rank"], x["error"]) for x in by_file["c_empty.stl"]], [("-1", "io_error")])
        self.assertIn("wrote", r.stdout)

    def test_the_plot_is_drawn_with_matplotlib_and_skipped_cleanly_without(self) -> None:
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "path.png"
            r = self.run_example("plot_path.py", "--goal", "base_x=3.5,base_y=1.5", "--out", str(out))
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertRegex(r.stdout, r"^jido: \d+ waypoints, length \d+\.\d+")
            try:
                import matplotlib  # noqa: F401
            except ImportError:
                self.assertIn("matplotlib is not installed: skipping the plot", r.stdout)
                self.assertFalse(out.exists())
            else:
                self.assertTrue(out.exists())
                self.assertEqual(out.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")


if __name__ == "__main__":
    unittest.main()
