"""Errors of the imap client: the server's JSON-RPC errors (RpcError, with the code names of
protocol/error_codes.h) and the transport's (ConnectionClosed)."""

from __future__ import annotations

import enum
from typing import Any, Optional


class ErrorCode(enum.IntEnum):
    """The error codes of the wire protocol imap/1 (protocol/PROTOCOL.md, "Error codes").

    The member names in lower case are the code names the server and this client use
    (``ErrorCode.NOT_FOUND.name.lower() == "not_found"``)."""

    PARSE_ERROR = -32700
    INVALID_REQUEST = -32600
    METHOD_NOT_FOUND = -32601
    INVALID_PARAMS = -32602
    INTERNAL_ERROR = -32603
    PLANNING_FAILED = -32000
    NO_IK_SOLUTION = -32001
    START_IN_COLLISION = -32002
    GOAL_IN_COLLISION = -32003
    TIMED_OUT = -32004
    CANCELLED = -32005
    BUSY = -32006
    NOT_FOUND = -32007
    UNAUTHORIZED = -32010
    REQUEST_TOO_LARGE = -32011
    IO_ERROR = -32012
    SHUTTING_DOWN = -32013
    VERSION_CONFLICT = -32014


def error_name(code: int) -> str:
    """The code name of `code` ("invalid_params", "not_found", ...); "unknown" for another number."""
    try:
        return ErrorCode(code).name.lower()
    except ValueError:
        return "unknown"


class RpcError(Exception):
    """An error reply of imapd: `code` (an int, compare with ErrorCode), `name` (its code name,
    "not_found"), `message` (the server's words, naming the field for -32602), `data` (the
    error's data member or None), `method` and `id` of the request it answers, and
    `scene_version` (data.scene_version when the server gave one)."""

    def __init__(self, code: int, message: str, data: Any = None, method: Optional[str] = None,
                 id: Any = None) -> None:
        self.code = int(code)
        self.name = error_name(self.code)
        self.message = message
        self.data = data
        self.method = method
        self.id = id
        super().__init__(f"{method + ': ' if method else ''}{message} ({self.code} {self.name})")

    @property
    def scene_version(self) -> Optional[int]:
        """The version of the active scene the request used (None when absent or null)."""
        if isinstance(self.data, dict):
            return self.data.get("scene_version")
        return None


class ConnectionClosed(ConnectionError):
    """The connection to imapd closed (or broke) before the reply came; the request may or may
    not have run."""
