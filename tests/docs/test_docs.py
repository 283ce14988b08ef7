"""Docs tested: every example request of protocol/PROTOCOL.md, README.md and
clients/python/README.md is sent to a live imapd and its reply checked against the documented one.

What counts as an example:
- a ```json block holding a JSON-RPC request (an object with "method"); the next ```json block,
  when it is a reply (an object with "result" or "error"), is its documented reply. A ```json
  block mentioning "method" that does not parse is a fault. Other ```json blocks are fragments.
- a ```json reply block with no request right before it documents the previous request again
  (e.g. Status "with no scene loaded", under its own markers);
- in ```sh blocks, each `imap call METHOD 'PARAMS'` line (the CLI's raw call): a request whose
  reply must be a result;
- a ```python block right after a `<!-- doctest: python -->` marker: run as a script (the port
  7070 replaced by the test server's); it must exit 0.

Markers, HTML comments right before a block (invisible when rendered), adjust one example:
- `<!-- doctest: map {"rover": "jido", ...} -->`: names replaced in the request (string values
  and object keys equal to one) — the example is of another scene than the bundled one;
- `<!-- doctest: imapd --empty-scene -->`: the server is started with these flags;
- `<!-- doctest: before REQUEST -->`: REQUEST (JSON) is sent first on the same connection and
  not waited for (a request for a Cancel example to stop);
- `<!-- doctest: error CODE -->`: the example's reply must be this error (no reply shown);
- `<!-- doctest: loose PATH ... -->`: members of the documented result not checked inside and
  allowed to be absent: maps keyed by names that vary (joints, rejection reasons) and members
  present only sometimes (`result.cache.reason`); `[]` stands for every array element and `*`
  for any member name (`result.grasps[].hand`, `result.final_world.robots.*.configuration`).

Checks: a documented result must be answered with a result (an error fails, with its message),
a documented error with an error of the same code; the reply's id is the request's; every member
of the documented result, at every depth (an array by its first element), is in the reply with
the same JSON type (a number is a number; a documented null accepts any value; an empty array in
either is not looked into), and the reply has no top-level member the documented result lacks. Each example runs on a fresh imapd (bundled default scene, models root,
--roadmap none), so examples that change the scene do not affect the others.
"""

from __future__ import annotations

import fnmatch
import json
import os
import re
import socket
import subprocess
import sys
import unittest
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))
from imapd_process import PACKAGE_DIR, SOURCE_DIR, Imapd  # noqa: E402

DOCUMENTS = ["protocol/PROTOCOL.md", "README.md", "clients/python/README.md"]
CALL_LINE = re.compile(r"""\bimap\s+call\s+([A-Za-z]+)\s+'([^']*)'""")
MARKER = re.compile(r"<!--\s*doctest:\s*(\w+)\s*(.*?)\s*-->", re.S)
REPLY_TIMEOUT = 300.0


@dataclass
class Example:
    """One example request of a document."""
    document: str
    line: int
    request: Optional[Dict[str, Any]] = None
    reply: Optional[Dict[str, Any]] = None      # the documented reply, if shown
    python: Optional[str] = None                # a python block to run instead
    names: Dict[str, str] = field(default_factory=dict)
    imapd_args: List[str] = field(default_factory=list)
    before: List[Dict[str, Any]] = field(default_factory=list)
    error: Optional[int] = None
    loose: List[str] = field(default_factory=list)

    def where(self) -> str:
        return f"{self.document}:{self.line}"


def fenced_blocks(text: str):
    """(language, body, first line number, markers) of each fenced block; markers are the
    doctest comments between the previous block and this one."""
    lines = text.split("\n")
    i = 0
    pending: List[tuple] = []
    since = 0
    while i < len(lines):
        m = re.match(r"^\s*```(\w*)\s*$", lines[i])
        if not m:
            i += 1
            continue
        between = "\n".join(lines[since:i])
        pending = [(k, v) for k, v in MARKER.findall(between)]
        start = i + 1
        j = start
        while j < len(lines) and not re.match(r"^\s*```\s*$", lines[j]):
            j += 1
        yield m.group(1), "\n".join(lines[start:j]), start, pending
        i = j + 1
        since = i


def apply_markers(ex: Example, markers: List[tuple]) -> None:
    for kind, arg in markers:
        if kind == "map":
            ex.names = json.loads(arg)
        elif kind == "imapd":
            ex.imapd_args = arg.split()
        elif kind == "before":
            ex.before.append(json.loads(arg))
        elif kind == "error":
            ex.error = int(arg)
        elif kind == "loose":
            ex.loose += arg.split()
        elif kind != "python":
            raise AssertionError(f"{ex.where()}: unknown doctest marker {kind!r}")


def extract(document: str) -> List[Example]:
    text = (SOURCE_DIR / document).read_text()
    examples: List[Example] = []
    last_request: Optional[Example] = None
    open_request: Optional[Example] = None  # a request whose reply block may follow
    for lang, body, line, markers in fenced_blocks(text):
        if lang == "json":
            try:
                value = json.loads(body)
            except ValueError:
                if '"method"' in body:
                    raise AssertionError(f"{document}:{line}: a request example that is not valid JSON")
                open_request = None
                continue
            if isinstance(value, dict) and "method" in value:
                ex = Example(document, line, request=value)
                apply_markers(ex, markers)
                examples.append(ex)
                last_request = open_request = ex
            elif isinstance(value, dict) and ("result" in value or "error" in value):
                if open_request is not None:
                    open_request.reply = value
                    apply_markers(open_request, markers)
                elif last_request is not None:
                    ex = Example(document, line, request=last_request.request, reply=value,
                                 names=dict(last_request.names))
                    apply_markers(ex, markers)
                    examples.append(ex)
                else:
                    raise AssertionError(f"{document}:{line}: a reply example with no request before it")
                open_request = None
            else:
                open_request = None
        elif lang in ("sh", "bash", "console"):
            open_request = None
            for k, text_line in enumerate(body.split("\n")):
                m = CALL_LINE.search(text_line)
                if m:
                    ex = Example(document, line + k, request={"jsonrpc": "2.0", "id": 1, "method": m.group(1),
                                                               "params": json.loads(m.group(2))})
                    apply_markers(ex, markers)
                    examples.append(ex)
        elif lang == "python" and any(k == "python" for k, _ in markers):
            open_request = None
            ex = Example(document, line, python=body)
            apply_markers(ex, markers)
            examples.append(ex)
        else:
            open_request = None
    return examples


def rename(value: Any, names: Dict[str, str]) -> Any:
    if isinstance(value, str):
        return names.get(value, value)
    if isinstance(value, list):
        return [rename(v, names) for v in value]
    if isinstance(value, dict):
        return {names.get(k, k): rename(v, names) for k, v in value.items()}
    return value


def json_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, list):
        return "array"
    return "object"


def exchange(port: int, lines: List[Dict[str, Any]], want_id: Any) -> Dict[str, Any]:
    """Sends `lines` on one connection and returns the reply whose id is `want_id`."""
    with socket.create_connection(("127.0.0.1", port), timeout=REPLY_TIMEOUT) as s:
        s.sendall("".join(json.dumps(r) + "\n" for r in lines).encode())
        f = s.makefile("rb")
        for raw in f:
            msg = json.loads(raw)
            if isinstance(msg, dict) and "id" in msg and msg["id"] == want_id and ("result" in msg or "error" in msg):
                return msg
    raise AssertionError("the connection closed before the reply")


def shape_faults(documented: Dict[str, Any], actual: Dict[str, Any], loose: List[str] = ()) -> List[str]:
    """What in `actual` (a reply's result) does not have the shape of `documented`."""
    faults: List[str] = []

    def is_loose(path: str) -> bool:
        return any(fnmatch.fnmatchcase(path, pattern.replace("[]", "[[]]")) for pattern in loose)

    def check(doc: Any, act: Any, path: str) -> None:
        if doc is None:
            return
        if json_type(act) != json_type(doc):
            faults.append(f"{path} is documented as {json_type(doc)} but the reply has {json_type(act)}")
        elif isinstance(doc, dict):
            for key, value in doc.items():
                sub = f"{path}.{key}"
                if is_loose(sub):
                    continue
                if key not in act:
                    faults.append(f"{sub} is documented but missing from the reply")
                else:
                    check(value, act[key], sub)
        elif isinstance(doc, list) and doc and act and not is_loose(path + "[]"):
            check(doc[0], act[0], path + "[]")

    check(documented, actual, "result")
    for key in actual:
        if key not in documented:
            faults.append(f"result.{key} is in the reply but not in the documented result")
    return faults


def run_example(ex: Example) -> List[str]:
    """The faults of one example (empty when it behaves as documented)."""
    with Imapd(ex.imapd_args) as server:
        if ex.python is not None:
            code = ex.python.replace("7070", str(server.port))
            env = dict(os.environ, PYTHONPATH=str(PACKAGE_DIR), PYTHONDONTWRITEBYTECODE="1")
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=REPLY_TIMEOUT,
                               env=env, cwd=str(SOURCE_DIR))
            return [] if r.returncode == 0 else [f"the python example exited {r.returncode}:\n{r.stdout}{r.stderr}"]
        assert ex.request is not None
        request = rename(ex.request, ex.names)
        reply = exchange(server.port, ex.before + [request], request.get("id"))
    documented = rename(ex.reply, ex.names) if ex.reply is not None else None
    want_error = ex.error if ex.error is not None else (
        documented["error"]["code"] if documented is not None and "error" in documented else None)
    faults = []
    if reply.get("id") != request.get("id"):
        faults.append(f"reply id {reply.get('id')!r}, request id {request.get('id')!r}")
    if want_error is not None:
        if "error" not in reply:
            faults.append(f"documented error {want_error}, the server answered a result")
        elif reply["error"]["code"] != want_error:
            faults.append(f"documented error {want_error}, the server answered {reply['error']}")
        return faults
    if "error" in reply:
        return faults + [f"documented as a result, the server answered the error {reply['error']}"]
    if documented is not None:
        faults += shape_faults(documented["result"], reply["result"], ex.loose)
    return faults


class DocsTest(unittest.TestCase):
    def check_document(self, document: str, at_least: int) -> None:
        examples = extract(document)
        self.assertGreaterEqual(len(examples), at_least, f"{document}: examples found")
        for ex in examples:
            with self.subTest(example=ex.where()):
                faults = run_example(ex)
                self.assertEqual(faults, [], f"{ex.where()} ({(ex.request or {}).get('method', 'python')})")

    def test_protocol_examples_answer_as_documented(self) -> None:
        self.check_document("protocol/PROTOCOL.md", at_least=15)

    def test_readme_examples_answer_as_documented(self) -> None:
        self.check_document("README.md", at_least=10)

    def test_python_readme_examples_answer_as_documented(self) -> None:
        self.check_document("clients/python/README.md", at_least=4)

    def test_a_wrong_documented_member_type_is_reported(self) -> None:
        self.assertEqual(shape_faults({"a": 1, "b": "x", "c": None}, {"a": 2.5, "b": "y", "c": [1]}), [])
        self.assertEqual(shape_faults({"a": 1, "b": "x"}, {"a": "1", "d": True}),
                         ["result.a is documented as number but the reply has string",
                          "result.b is documented but missing from the reply",
                          "result.d is in the reply but not in the documented result"])

    def test_nested_members_are_checked_unless_loose(self) -> None:
        doc = {"s": {"n": 1, "m": {"k": "x"}}, "g": [{"q": {"e": 1.0}, "h": {"j1": 0.1}}]}
        act = {"s": {"n": 2, "m": {"k": 3}}, "g": [{"q": {}, "h": {"j2": 0.2}}]}
        self.assertEqual(shape_faults(doc, act), [
            "result.s.m.k is documented as string but the reply has number",
            "result.g[].q.e is documented but missing from the reply",
            "result.g[].h.j1 is documented but missing from the reply"])
        self.assertEqual(shape_faults(doc, act, ["result.s.m.k", "result.g[].q.e", "result.g[].h"]), [])
        self.assertEqual(shape_faults({"w": {"r": {"a": {"c": {"x": 1}}}}}, {"w": {"r": {"a": {"c": {}}}}},
                                      ["result.w.r.*.c"]), [])

    def test_the_extractor_pairs_requests_with_their_replies(self) -> None:
        by_method = {}
        for ex in extract("protocol/PROTOCOL.md"):
            by_method.setdefault(ex.request["method"], []).append(ex)
        for method in ("Status", "Inspect", "Cancel", "Scenes", "LoadScene", "UpdateScene", "GraspPlan",
                       "Decompose", "PlanPath", "PickPlace", "HandOver"):
            self.assertIn(method, by_method)
            for ex in by_method[method]:
                self.assertIsNotNone(ex.reply, f"{ex.where()}: no documented reply")
                self.assertEqual(ex.reply.get("id"), ex.request.get("id"), ex.where())


if __name__ == "__main__":
    unittest.main()
