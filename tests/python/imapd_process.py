"""Test helper: runs imapd as a child process on a free port, like tests/e2e/imapd_process.h
(`--listen 127.0.0.1:0`, the port read off its "listening on HOST:PORT" log line, `--roadmap
none` unless asked, the bundled default scene and models root), and collects its log.

The imapd binary is $IMAP_IMAPD (ctest passes $<TARGET_FILE:imapd>), else build/server/imapd
of the source tree; without either the tests are skipped. The source tree is $IMAP_SOURCE_DIR,
else the one holding this file. The package under test is clients/python of the source tree
unless $IMAP_PYTHON_PATH names another directory (an installed copy). $IMAP_TEST_TIME_SCALE
scales the tests' time margins (sanitizer builds).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
import unittest
from pathlib import Path
from typing import List, Optional, Sequence

SOURCE_DIR = Path(os.environ.get("IMAP_SOURCE_DIR") or Path(__file__).resolve().parents[2])
PACKAGE_DIR = Path(os.environ.get("IMAP_PYTHON_PATH") or SOURCE_DIR / "clients" / "python")
if str(PACKAGE_DIR) not in sys.path:
    sys.path.insert(0, str(PACKAGE_DIR))

# Sanitizer builds run several times slower: time margins are multiplied by this (ctest sets it
# as tests/CMakeLists.txt does IMAP_TEST_TIME_SCALE for the C++ tests).
TIME_SCALE = float(os.environ.get("IMAP_TEST_TIME_SCALE") or 1.0)

DEFAULT_SCENE = SOURCE_DIR / "deploy" / "scenes" / "default.json"
MODELS_ROOT = SOURCE_DIR / "deploy" / "models"


def imapd_path() -> str:
    """The imapd binary; raises unittest.SkipTest when none is configured or built."""
    configured = os.environ.get("IMAP_IMAPD")
    if configured:
        if not os.access(configured, os.X_OK):
            raise FileNotFoundError(f"IMAP_IMAPD={configured} is not an executable")
        return configured
    built = SOURCE_DIR / "build" / "server" / "imapd"
    if os.access(built, os.X_OK):
        return str(built)
    raise unittest.SkipTest("no imapd: set IMAP_IMAPD or build build/server/imapd")


class Imapd:
    """imapd on 127.0.0.1:<free port> with `args` after the defaults (--roadmap none, --workers
    2, the default scene unless --empty-scene or --scene is given, the bundled models root)."""

    def __init__(self, args: Sequence[str] = (), timeout: float = 30.0) -> None:
        args = list(args)
        argv: List[str] = [imapd_path(), "--listen", "127.0.0.1:0"]
        if "--roadmap" not in args:
            argv += ["--roadmap", "none"]
        if "--workers" not in args:
            argv += ["--workers", "2"]
        if "--empty-scene" not in args and "--scene" not in args:
            argv += ["--scene", str(DEFAULT_SCENE)]
        if "--models-root" not in args:
            argv += ["--models-root", str(MODELS_ROOT)]
        argv += args
        self.argv = argv
        self.lines: List[str] = []
        self.port = 0
        self._cv = threading.Condition()
        self._eof = False
        self.proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, text=True, errors="replace")
        self._reader = threading.Thread(target=self._read_log, daemon=True)
        self._reader.start()
        pattern = re.compile(r"listening on ([0-9.]+):([0-9]+)")
        deadline = time.monotonic() + timeout
        with self._cv:
            while not self.port and not self._eof and time.monotonic() < deadline:
                for line in self.lines:
                    m = pattern.search(line)
                    if m:
                        self.port = int(m.group(2))
                        break
                else:
                    self._cv.wait(0.05)
        if not self.port:
            self.kill()
            raise RuntimeError("imapd did not start:\n" + "\n".join(self.lines))

    def _read_log(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            with self._cv:
                self.lines.append(line.rstrip("\n"))
                self._cv.notify_all()
        self.proc.stderr.close()
        with self._cv:
            self._eof = True
            self._cv.notify_all()

    def log(self) -> str:
        with self._cv:
            return "\n".join(self.lines)

    def stop(self, timeout: float = 30.0) -> Optional[int]:
        """SIGTERM, then the exit code (SIGKILL after `timeout`: None)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill()
                return None
        self._reader.join(5)
        return self.proc.returncode

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(5)

    def __enter__(self) -> "Imapd":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


class ImapdSuite:
    """Mixin for a unittest.TestCase (listed first in the bases): one imapd (default scene) for the
    whole class as `cls.server`, stopped after its last test, which fails unless it exits 0."""

    server: Imapd

    @classmethod
    def setUpClass(cls) -> None:
        super().setUpClass()  # type: ignore[misc]
        cls.server = Imapd()

    @classmethod
    def tearDownClass(cls) -> None:
        code = cls.server.stop()
        assert code == 0, f"imapd exit code {code}\n{cls.server.log()}"
        super().tearDownClass()  # type: ignore[misc]
