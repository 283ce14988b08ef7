"""imap.AsyncClient: the asyncio client of imapd, with the same methods as imap.Client.

    async with imap.AsyncClient("127.0.0.1", 7070) as c:
        status = await c.status()
        grasps, path = await asyncio.gather(c.grasp_plan(object={"shape": "mug"}),
                                            c.plan_path(robot="jido", goal={"base_x": 3.0}))

Every method is a coroutine; requests run concurrently on one connection (pipelining).
Cancelling the task that awaits a call (task.cancel(), asyncio.wait_for's timeout) also sends
Cancel for its request, so the server stops working on it. `start()` returns an AsyncCall
(awaitable, with `id` and `cancel()`). `on_progress` callbacks run on the event loop.
Use it from one event loop (the loop that connected it).
"""

from __future__ import annotations

import asyncio
import itertools
import json
from typing import Any, Callable, Dict, Optional, Union

from . import methods as m
from . import types as t
from .client import ProgressCallback, _notify_progress, _settle, encode_request
from .errors import ConnectionClosed, ErrorCode, RpcError

# Longest reply line accepted [bytes] (the server's default --max-request-bytes is 64 MiB;
# replies with inline meshes can be larger).
_LINE_LIMIT = 1 << 30


class AsyncCall:
    """A request in flight (AsyncClient.start): `await call` gives the typed result (RpcError for
    an error reply); `id`, `method`; `await call.cancel()` asks the server to stop it (True when
    it did, False when it had already answered)."""

    def __init__(self, client: "AsyncClient", id: int, method: str, spec: Optional[m.MethodSpec],
                 on_progress: Optional[ProgressCallback]) -> None:
        self.id = id
        self.method = method
        self.reply: Optional[Dict[str, Any]] = None
        self._client = client
        self._spec = spec
        self._on_progress = on_progress
        self._future: "asyncio.Future[Any]" = asyncio.get_running_loop().create_future()

    def __await__(self) -> Any:
        return self._wait().__await__()

    async def _wait(self) -> Any:
        try:
            return await asyncio.shield(self._future)
        except asyncio.CancelledError:
            if not self._future.done():
                self._client._cancel_soon(self.id)
            raise

    def done(self) -> bool:
        """True once the reply (or the connection's end) came."""
        return self._future.done()

    async def cancel(self) -> bool:
        """Asks the server to stop this request (a Cancel on the same connection); True when it
        did (awaiting the call then raises RpcError cancelled), False when it had answered."""
        if self.done():
            return False
        try:
            await self._client.cancel(self.id)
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
        # A failed call nobody awaits must not log "exception was never retrieved".
        if self._future.done() and not self._future.cancelled():
            self._future.exception()

    def __repr__(self) -> str:
        return f"<imap.AsyncCall {self.method} id={self.id} {'done' if self.done() else 'running'}>"


class AsyncClient:
    """The asyncio client of the imapd at `host`:`port` (`token` sent as auth). `timeout`: the
    longest wait for a reply [s] (None: forever), after it Cancel is sent and TimeoutError
    raised. Connects on `await connect()`, `async with`, or the first call (and again on demand
    after the connection closed)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 7070, token: Optional[str] = None,
                 timeout: Optional[float] = 60.0, connect_timeout: float = 10.0) -> None:
        self.host = host
        self.port = port
        self.token = token
        self.timeout = timeout
        self.connect_timeout = connect_timeout
        self._ids = itertools.count(1)
        self._pending: Dict[Any, AsyncCall] = {}
        self._writer: Optional[asyncio.StreamWriter] = None
        self._reader_task: Optional["asyncio.Task[None]"] = None
        self._connecting: Optional[asyncio.Lock] = None
        self._background: set = set()
        self._closed = False

    async def connect(self) -> "AsyncClient":
        """Opens the connection (nothing when it is open)."""
        if self._closed:
            raise ConnectionClosed("the client is closed")
        if self._connecting is None:
            self._connecting = asyncio.Lock()
        async with self._connecting:
            if self._writer is None:
                reader, writer = await asyncio.wait_for(
                    asyncio.open_connection(self.host, self.port, limit=_LINE_LIMIT), self.connect_timeout)
                self._writer = writer
                self._reader_task = asyncio.create_task(self._read_loop(reader, writer))
        return self

    async def close(self) -> None:
        """Closes the connection; pending calls fail with ConnectionClosed."""
        self._closed = True
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()
            try:
                await writer.wait_closed()
            except OSError:
                pass
        if self._reader_task is not None:
            try:
                await self._reader_task
            except Exception:
                pass
        for task in list(self._background):
            try:
                await task
            except Exception:
                pass

    async def __aenter__(self) -> "AsyncClient":
        return await self.connect()

    async def __aexit__(self, *exc: Any) -> None:
        await self.close()

    async def _read_loop(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        reason = "the server closed the connection"
        try:
            while True:
                line = await reader.readline()
                if not line:
                    break
                line = line.strip()
                if not line:
                    continue
                try:
                    msg = json.loads(line)
                except ValueError:
                    continue
                self._dispatch(msg)
        except (OSError, asyncio.IncompleteReadError, ValueError) as e:
            reason = f"the connection broke: {e}"
        finally:
            if self._writer is writer:
                self._writer = None
            pending, self._pending = self._pending, {}
            for call in pending.values():
                call._finish(None, ConnectionClosed(f"{call.method} (id {call.id}): {reason} before the reply"))

    def _dispatch(self, msg: Any) -> None:
        if isinstance(msg, list):
            for item in msg:
                self._dispatch(item)
            return
        if not isinstance(msg, dict):
            return
        if "id" not in msg and msg.get("method") == "Progress":
            params = msg.get("params") or {}
            call = self._pending.get(params.get("id"))
            if call is not None:
                call._progress(t.decode(t.Progress, params))
            return
        if "result" in msg or "error" in msg:
            call = self._pending.pop(msg.get("id"), None)
            if call is not None:
                call._finish(msg)

    async def start(self, method: str, /, *args: Any, **kwargs: Any) -> AsyncCall:
        """Sends a request (a Python or wire method name) and returns its AsyncCall without
        waiting for the reply; params checked as by the typed methods."""
        spec = m.lookup(method)
        if spec is None:
            raise TypeError(f"unknown method {method!r} (known: {', '.join(m.BY_NAME)}); AsyncClient.call "
                            "sends any method name")
        params, envelope = m.build_params(spec, args, kwargs)
        return await self._send(spec.wire, params, spec, envelope.get("timeout_ms"), envelope.get("on_progress"))

    async def call(self, wire_method: str, params: Optional[Dict[str, Any]] = None, *,
                   timeout_ms: Optional[int] = None, on_progress: Optional[ProgressCallback] = None) -> Any:
        """Sends `wire_method` with `params` as given and returns the raw JSON result."""
        return await self._wait(await self._send(wire_method, params or {}, None, timeout_ms, on_progress))

    async def _send(self, wire: str, params: Dict[str, Any], spec: Optional[m.MethodSpec],
                    timeout_ms: Optional[int], on_progress: Optional[ProgressCallback]) -> AsyncCall:
        await self.connect()
        id = next(self._ids)
        call = AsyncCall(self, id, wire, spec, on_progress)
        writer = self._writer
        if writer is None:
            raise ConnectionClosed(f"{wire}: not connected to {self.host}:{self.port}")
        self._pending[id] = call
        try:
            writer.write(encode_request(id, wire, params, self.token, timeout_ms, on_progress is not None))
            await writer.drain()
        except OSError as e:
            self._pending.pop(id, None)
            raise ConnectionClosed(f"{wire}: cannot send to {self.host}:{self.port}: {e}") from e
        return call

    async def _wait(self, call: AsyncCall) -> Any:
        try:
            return await asyncio.wait_for(call._wait(), self.timeout)
        except asyncio.TimeoutError:  # wait_for cancelled call._wait(), which sent Cancel
            raise TimeoutError(f"{call.method} (id {call.id}): no reply within {self.timeout} s") from None

    def _cancel_soon(self, id: Any) -> None:
        """Sends Cancel for `id` in the background (from a cancelled awaiter)."""
        if self._writer is None or id not in self._pending:
            return

        async def send() -> None:
            try:
                await self._send("Cancel", {"id": id}, m.BY_NAME["cancel"], None, None)
            except (OSError, ConnectionClosed):
                pass

        task = asyncio.get_running_loop().create_task(send())
        self._background.add(task)
        task.add_done_callback(self._background.discard)

    async def cancel(self, id: Union[int, str, AsyncCall]) -> t.CancelResult:
        """Cancel: stops the request `id` (or the AsyncCall) in flight on this connection;
        RpcError -32007 when it is not in flight."""
        if isinstance(id, AsyncCall):
            id = id.id
        return await self._wait(await self._send("Cancel", {"id": id}, m.BY_NAME["cancel"], None, None))


def _async_method(spec: m.MethodSpec) -> Callable[..., Any]:
    async def method(self: AsyncClient, *args: Any, **kwargs: Any) -> Any:
        return await self._wait(await self.start(spec.name, *args, **kwargs))

    method.__name__ = spec.name
    method.__qualname__ = f"AsyncClient.{spec.name}"
    method.__doc__ = m.docstring(spec, asynchronous=True)
    method.__signature__ = m.signature(spec)  # type: ignore[attr-defined]
    return method


for _spec in m.METHODS:
    if _spec.name != "cancel":
        setattr(AsyncClient, _spec.name, _async_method(_spec))
