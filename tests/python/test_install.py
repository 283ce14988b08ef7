"""`pip install clients/python` gives an importable `imap` that talks to imapd: installed with
the interpreter's pip (no network: no build isolation, no index, no dependencies) into a
temporary target directory, imported from there in a fresh interpreter."""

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


class InstallTest(unittest.TestCase):
    def test_pip_installs_the_package_and_it_talks_to_imapd(self) -> None:
        missing = [m for m in ("pip", "setuptools", "wheel")
                   if subprocess.run([sys.executable, "-c", f"import {m}"], capture_output=True).returncode != 0]
        self.assertEqual(missing, [], f"{sys.executable} lacks {', '.join(missing)} (Debian: python3-pip "
                                      "python3-setuptools python3-wheel, deploy/setup.sh installs them)")
        with tempfile.TemporaryDirectory() as d:
            # A copy: building in place would leave build/ and *.egg-info in the source tree.
            src = Path(d) / "src"
            shutil.copytree(PACKAGE_SOURCE, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
            target = Path(d) / "site"
            r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                                "--no-index", "--disable-pip-version-check", "--target", str(target), str(src)],
                               capture_output=True, text=True, timeout=300)
            self.assertEqual(r.returncode, 0, f"pip install failed:\n{r.stdout}\n{r.stderr}")
            self.assertTrue((target / "imap" / "__init__.py").exists())
            self.assertTrue((target / "imap" / "py.typed").exists())
            self.assertFalse((target / "examples").exists())
            with Imapd() as server:
                code = ("import imap, sys; c = imap.Client(port=int(sys.argv[1])); "
                        "print(imap.__file__); print(imap.__version__); print(c.status().scene.name); c.close()")
                env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
                env["PYTHONPATH"] = str(target)
                r = subprocess.run([sys.executable, "-c", code, str(server.port)], capture_output=True, text=True,
                                   timeout=60, env=env, cwd=d)
            self.assertEqual(r.returncode, 0, r.stderr)
            path, version, scene = r.stdout.split()
            self.assertTrue(path.startswith(str(target)), path)
            self.assertEqual(version, "0.1.0")
            self.assertEqual(scene, "default")


if __name__ == "__main__":
    unittest.main()
