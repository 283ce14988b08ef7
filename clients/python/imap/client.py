"""imap.Client: a thread-safe, pipelining client of imapd (JSON-RPC 2.0, one message per line
over TCP; protocol/PROTOCOL.md).

Threading: one Client may be shared by any number of threads. Each request gets its own id;
requests are written whole under a lock, so several may be in flight on the one connection
(the server answers in completion order, matched by id). A reader thread reads every reply and
Progress notification; `on_progress` callbacks and Call.add_done_callback callbacks run on that
thread and must not block (an exception they raise is reported with warnings.warn and dropped).
A blocking call may be stopped from another thread with `client.cancel(call)` / `call.cancel()`
(the server answers the stopped request -32005, raised as RpcError).
"""

from __future__ import annotations

import concurrent.futures
import itertools
import json
import socket
import threading
import warnings
from typing import Any, Callable, Dict, Optional, Union

from . import methods as m
from . import types as t
from .errors import ConnectionClosed, ErrorCode, RpcError

ProgressCallback = Callable[[t.Progress], None]


def encode_request(id: Any, wire_method: str, params: Optional[Dict[str, Any]], token: Optional[str],
                   timeout_ms: Optional[int] = None, progress: bool = False) -> bytes:
    """One request line ('\\n' included): the JSON-RPC envelope with `auth`, `timeout_ms` and
    `progress` when given."""
    msg: Dict[str, Any] = {"jsonrpc": "2.0", "id": id, "method": wire_method}
    if params:
        msg["params"] = t.to_wire(params)
    if token is not None:
        msg["auth"] = token
    if timeout_ms is not None:
        msg["timeout_ms"] = timeout_ms
    if progress:
        msg["progress"] = True
    return (json.dumps(msg, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


def decode_result(spec: Optional[m.MethodSpec], result: Any) -> Any:
    """The typed result of a reply (the raw JSON for a method without a spec)."""
    if spec is None or not isinstance(result, dict):
        return result
    return t.decode(spec.result, result)


def error_of(reply: Dict[str, Any], method: Optional[str]) -> RpcError:
    e = reply.get("error") or {}
    return RpcError(e.get("code", ErrorCode.INTERNAL_ERROR), e.get("message", ""), e.get("data"), method,
                    reply.get("id"))


def _report_callback_error(what: str, exc: BaseException) -> None:
    warnings.warn(f"imap: {what} raised {exc!r}; ignored", RuntimeWarning, stacklevel=2)


def _notify_progress(on_progress: Optional[ProgressCallback], p: t.Progress) -> None:
    """Runs a call's progress callback; what it raises is reported, never propagated (a callback
    must not stop the reader)."""
    if on_progress is not None:
        try:
            on_progress(p)
        except Exception as exc:
            _report_callback_error("on_progress", exc)


def _settle(future: Any, reply: Optional[Dict[str, Any]], exc: Optional[BaseException],
            spec: Optional[m.MethodSpec], method: str) -> None:
    """Completes a call's future (concurrent.futures or asyncio, not yet done) from its reply:
    `exc` when given, the RpcError of an error reply, else the decoded result (or the error of a
    reply that does not decode)."""
    if exc is not None:
        future.set_exception(exc)
    elif reply is not None and "error" in reply:
        future.set_exception(error_of(reply, method))
    else:
        try:
            future.set_result(decode_result(spec, reply.get("result") if reply else None))
        except Exception as e:
            future.set_exception(e)


class Call:
    """A request in flight (Client.start): its `id` and `method`; `result()` waits for the typed
    result (raising RpcError for an error reply), `cancel()` asks the server to stop it,
    `done()` tells whether the reply came, `reply` is the whole reply JSON once it came."""

    def __init__(self, client: "Client", id: int, method: str, spec: Optional[m.MethodSpec],
                 on_progress: Optional[ProgressCallback]) -> None:
        self.id = id
        self.method = method
        self.reply: Optional[Dict[str, Any]] = None
        self._client = client
        self._spec = spec
        self._on_progress = on_progress
        self._future: "concurrent.futures.Future[Any]" = concurrent.futures.Future()

    def result(self, timeout: Optional[float] = None) -> Any:
        """The typed result; waits at most `timeout` s (None: forever) and raises TimeoutError
        after it (the request keeps running: cancel() stops it). RpcError for an error reply,
        ConnectionClosed when the connection closed first."""
        try:
            return self._future.result(timeout)
        except concurrent.futures.TimeoutError:
            raise TimeoutError(f"{self.method} (id {self.id}): no reply within {timeout} s") from None

    def exception(self, timeout: Optional[float] = None) -> Optional[BaseException]:
        """The RpcError or ConnectionClosed of the call, None when it succeeded (waits like result)."""
        try:
            return self._future.exception(timeout)
        except concurrent.futures.TimeoutError:
            raise TimeoutError(f"{self.method} (id {self.id}): no reply within {timeout} s") from None

    def done(self) -> bool:
        """True once the reply (or the connection's end) came."""
        return self._future.done()

    def add_done_callback(self, fn: Callable[["Call"], None]) -> None:
        """Calls fn(call) once the reply came (at once when it already did), on the reader thread."""
        self._future.add_done_callback(lambda _f: fn(self))

    def cancel(self) -> bool:
        """Asks the server to stop this request (a Cancel on the same connection); True when the
        server stopped it (it then answers -32005 cancelled), False when it had already answered."""
        if self.done():
            return False
        try:
            self._client.cancel(self.id)
            return True
        except RpcError as e:
            if e.code == ErrorCode.NOT_FOUND:
                return False
            raise

    def _progress(self, p: t.Progress) -> None:
        _notify_progress(self._on_progress, p)

    def _finish(self, reply: Optional[Dict[str, Any]], exc: Optional[BaseException] = None) -> None:
        if self._future.done():
            return
        self.reply = reply
        _settle(self._future, reply, exc, self._spec, self.method)

    def __repr__(self) -> str:
        return f"<imap.Call {self.method} id={self.id} {'done' if self.done() else 'running'}>"


class Client:
    """A client of the imapd at `host`:`port`. `token`: sent as `auth` on every request (imapd
    --token). `timeout`: the longest wait for a reply [s] (None: forever); a call that waits
    longer sends Cancel for its request and raises TimeoutError. `connect_timeout`: for the TCP
    connect [s]. The connection opens at once and again on demand after it closed. Use as a
    context manager, or close().

    One method per server method (status, scenes, cancel, inspect, decompose, grasp_plan,
    plan_path, pick_place, hand_over, load_scene, update_scene, unload_scene) taking the params
    as keyword arguments and returning the result dataclass; `start(method, ...)` sends without
    waiting and returns a Call; `call(wire_method, params)` returns the raw JSON result."""

    def __init__(self, host: str = "127.0.0.1", port: int = 7070, token: Optional[str] = None,
                 timeout: Optional[float] = 60.0, connect_timeout: float = 10.0) -> None:
        self.host = host
        self.port = port
        self.token = token
        self.timeout = timeout
        self.connect_timeout = connect_timeout
        self._ids = itertools.count(1)
        self._lock = threading.Lock()        # guards the socket, the reader and _pending
        self._write_lock = threading.Lock()  # one request line at a time
        self._pending: Dict[Any, Call] = {}
        self._sock: Optional[socket.socket] = None
        self._reader: Optional[threading.Thread] = None
        self._closed = False
        self._connect()

    # -- connection

    def _connect(self) -> socket.socket:
        with self._lock:
            if self._closed:
                raise ConnectionClosed("the client is closed")
            if self._sock is not None:
                return self._sock
            sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout)
            sock.settimeout(None)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._sock = sock
            self._reader = threading.Thread(target=self._read_loop, args=(sock,), name="imap-client-reader",
                                            daemon=True)
            self._reader.start()
            return sock

    def close(self) -> None:
        """Closes the connection (the server cancels what is still in flight on it); pending
        calls fail with ConnectionClosed."""
        with self._lock:
            self._closed = True
            sock, self._sock = self._sock, None
            reader = self._reader
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()
        if reader is not None and reader is not threading.current_thread():
            reader.join(timeout=5)

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def _read_loop(self, sock: socket.socket) -> None:
        reason = "the server closed the connection"
        try:
            f = sock.makefile("rb")
            for line in f:
                line = line.strip()
                if not line:
                    continue
                try:
                    msg = json.loads(line)
                except ValueError:
                    continue
                self._dispatch(msg)
        except OSError as e:
            reason = f"the connection broke: {e}"
        finally:
            with self._lock:
                if self._sock is sock:
                    self._sock = None
                pending, self._pending = self._pending, {}
            try:
                sock.close()
            except OSError:
                pass
            for call in pending.values():
                call._finish(None, ConnectionClosed(f"{call.method} (id {call.id}): {reason} before the reply"))

    def _dispatch(self, msg: Any) -> None:
        if isinstance(msg, list):  # a batch reply
            for item in msg:
                self._dispatch(item)
            return
        if not isinstance(msg, dict):
            return
        if "id" not in msg and msg.get("method") == "Progress":
            params = msg.get("params") or {}
            with self._lock:
                call = self._pending.get(params.get("id"))
            if call is not None:
                call._progress(t.decode(t.Progress, params))
            return
        if "result" in msg or "error" in msg:
            with self._lock:
                call = self._pending.pop(msg.get("id"), None)
            if call is not None:
                call._finish(msg)

    # -- requests

    def start(self, method: str, /, *args: Any, **kwargs: Any) -> Call:
        """Sends a request without waiting; returns its Call. `method` is a Python name
        ("grasp_plan") or a wire name ("GraspPlan"); the params are checked as the typed methods
        check them (TypeError for an unknown one, naming the closest)."""
        spec = m.lookup(method)
        if spec is None:
            raise TypeError(f"unknown method {method!r}" + (
                f"; did you mean {m.closest(method, list(m.BY_NAME))}?" if m.closest(method, list(m.BY_NAME)) else
                f" (known: {', '.join(m.BY_NAME)}); Client.call sends any method name"))
        params, envelope = m.build_params(spec, args, kwargs)
        return self._send(spec.wire, params, spec, envelope.get("timeout_ms"), envelope.get("on_progress"))

    def call(self, wire_method: str, params: Optional[Dict[str, Any]] = None, *, timeout_ms: Optional[int] = None,
             on_progress: Optional[ProgressCallback] = None) -> Any:
        """Sends `wire_method` with `params` as given (no checks here: the server's apply) and
        returns the raw JSON result; RpcError for an error reply."""
        c = self._send(wire_method, params or {}, None, timeout_ms, on_progress)
        return self._wait(c)

    def _send(self, wire: str, params: Dict[str, Any], spec: Optional[m.MethodSpec], timeout_ms: Optional[int],
              on_progress: Optional[ProgressCallback]) -> Call:
        id = next(self._ids)
        line = encode_request(id, wire, params, self.token, timeout_ms, on_progress is not None)
        call = Call(self, id, wire, spec, on_progress)
        for attempt in (0, 1):
            sock = self._connect()
            with self._lock:
                self._pending[id] = call
            try:
                with self._write_lock:
                    sock.sendall(line)
                return call
            except OSError as e:
                with self._lock:
                    self._pending.pop(id, None)
                    if self._sock is sock:
                        self._sock = None
                try:
                    sock.close()
                except OSError:
                    pass
                if attempt == 1:
                    raise ConnectionClosed(f"{wire}: cannot send to {self.host}:{self.port}: {e}") from e
        raise AssertionError("unreachable")

    def _wait(self, call: Call) -> Any:
        try:
            return call.result(self.timeout)
        except TimeoutError:
            self._cancel_quietly(call)
            raise
        except KeyboardInterrupt:
            self._cancel_quietly(call)
            raise

    def _cancel_quietly(self, call: Call, wait: float = 2.0) -> None:
        """Sends Cancel for `call` and waits at most `wait` s for the server's answer to it, so
        that the server has stopped the request when the caller sees the exception."""
        if call.done():
            return
        try:
            self._send("Cancel", {"id": call.id}, m.BY_NAME["cancel"], None, None).exception(wait)
        except (OSError, ConnectionClosed, TimeoutError):
            pass

    def cancel(self, id: Union[int, str, Call]) -> t.CancelResult:
        """Cancel: stops the request `id` (or the Call) in flight on this connection; RpcError
        -32007 when no such request is in flight (it has answered already)."""
        if isinstance(id, Call):
            id = id.id
        return self._wait(self._send("Cancel", {"id": id}, m.BY_NAME["cancel"], None, None))

    def in_flight(self) -> int:
        """The number of requests sent and not yet answered."""
        with self._lock:
            return len(self._pending)


def _sync_method(spec: m.MethodSpec) -> Callable[..., Any]:
    def method(self: Client, *args: Any, **kwargs: Any) -> Any:
        return self._wait(self.start(spec.name, *args, **kwargs))

    method.__name__ = spec.name
    method.__qualname__ = f"Client.{spec.name}"
    method.__doc__ = m.docstring(spec, asynchronous=False)
    method.__signature__ = m.signature(spec)  # type: ignore[attr-defined]
    return method


for _spec in m.METHODS:
    if _spec.name != "cancel":
        setattr(Client, _spec.name, _sync_method(_spec))
