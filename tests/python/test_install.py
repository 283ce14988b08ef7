"""`pip install clients/python` gives an importable `imap` that talks to imapd: installed with
the interpreter's pip (no network: no build isolation, no index, no dependencies) into a
temporary target directory and into a temporary venv, imported from there in a fresh interpreter."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

from imapd_process import SOURCE_DIR, Imapd

PACKAGE_SOURCE = SOURCE_DIR / "clients" / "python"


# Imports the installed package (from wherever the interpreter finds it) and asks imapd its status.
PROBE = ("import imap, sys; c = imap.Client(port=int(sys.argv[1])); "
         "print(imap.__file__); print(imap.__version__); print(c.status().scene.name); c.close()")


def copy_package(d: str) -> Path:
    """A copy of clients/python: building in place would leave build/ and *.egg-info in the tree."""
    src = Path(d) / "src"
    shutil.copytree(PACKAGE_SOURCE, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    return src


PIP_OFFLINE = ["--no-deps", "--no-build-isolation", "--no-index", "--disable-pip-version-check"]


class InstallTest(unittest.TestCase):
    def setUp(self) -> None:
        missing = [m for m in ("pip", "setuptools", "wheel", "venv")
                   if subprocess.run([sys.executable, "-c", f"import {m}"], capture_output=True).returncode != 0]
        self.assertEqual(missing, [], f"{sys.executable} lacks {', '.join(missing)} (Debian: python3-pip "
                                      "python3-setuptools python3-wheel python3-venv, deploy/setup.sh installs them)")

    def probe(self, python: str, env: dict, cwd: str) -> tuple:
        with Imapd() as server:
            r = subprocess.run([python, "-c", PROBE, str(server.port)], capture_output=True, text=True,
                               timeout=60, env=env, cwd=cwd)
        self.assertEqual(r.returncode, 0, r.stderr)
        path, version, scene = r.stdout.split()
        return path, version, scene

    def test_pip_installs_the_package_into_a_target_directory(self) -> None:
        with tempfile.TemporaryDirectory() as d:
            src = copy_package(d)
            target = Path(d) / "site"
            r = subprocess.run([sys.executable, "-m", "pip", "install", *PIP_OFFLINE, "--target", str(target), str(src)],
                               capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, f"pip install failed:\n{r.stdout}\n{r.stderr}")
            self.assertTrue((target / "imap" / "__init__.py").exists())
            self.assertTrue((target / "imap" / "py.typed").exists())
            self.assertFalse((target / "examples").exists())
            env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
            env["PYTHONPATH"] = str(target)
            path, version, scene = self.probe(sys.executable, env, d)
            self.assertTrue(path.startswith(str(target)), path)
            self.assertEqual((version, scene), ("0.1.0", "default"))

    def test_pip_installs_the_package_into_a_venv(self) -> None:
        with tempfile.TemporaryDirectory() as d:
            src = copy_package(d)
            venv = Path(d) / "venv"
            # System site packages: the venv's pip builds with the system's setuptools and wheel.
            r = subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stderr)
            python = str(venv / "bin" / "python")
            env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_TARGET", "PIP_PREFIX")}
            r = subprocess.run([python, "-m", "pip", "install", *PIP_OFFLINE, str(src)], capture_output=True,
                               text=True, timeout=300, env=env, cwd=d)
            self.assertEqual(r.returncode, 0, f"pip install failed:\n{r.stdout}\n{r.stderr}")
            path, version, scene = self.probe(python, env, d)
            self.assertTrue(path.startswith(str(venv)), path)
            self.assertEqual((version, scene), ("0.1.0", "default"))


if __name__ == "__main__":
    unittest.main()
