"""The server's methods as the clients offer them: the Python name, the wire name, the params
(exactly those the server's strict decoders accept, protocol/types/*.cpp) and the result type.

Both clients (imap.Client, imap.AsyncClient) get one method per entry, generated from this
table; their params are keyword arguments (the required ones may also be given by position),
checked before anything is sent: an unknown name raises TypeError naming the closest known one,
as the server does for a param it does not know.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Sequence, Tuple, Type

from . import types as t

# Keyword arguments every method takes besides its params.
#   timeout_ms:  the request's deadline on the server [ms] (the envelope member timeout_ms)
#   on_progress: a callable(imap.Progress), called for each Progress notification of the
#                request (sets the envelope member progress: true)
ENVELOPE_KWARGS = ("timeout_ms", "on_progress")

# Python spellings of wire names that are Python keywords.
ALIASES = {"lambda_": "lambda"}

_DECOMPOSITION_OPTIONS = ("method", "lambda", "lambda_mode", "max_parts", "min_part_volume",
                          "relative_min_volume", "fan_steps", "iad", "max_triangles", "repair")


@dataclass(frozen=True)
class MethodSpec:
    """One server method: `name` (Python), `wire` (JSON-RPC method), `required` and `optional`
    params (wire names), the `result` dataclass and a one-line `doc`."""
    name: str
    wire: str
    required: Tuple[str, ...]
    optional: Tuple[str, ...]
    result: Type[Any]
    doc: str

    @property
    def params(self) -> Tuple[str, ...]:
        """Every param (wire names), the required ones first."""
        return self.required + self.optional


METHODS: Tuple[MethodSpec, ...] = (
    MethodSpec("status", "Status", (), (), t.StatusResult,
               "Server version, pool, the active scene, roadmaps and cache folders."),
    MethodSpec("scenes", "Scenes", (), (), t.ScenesResult, "The loaded scenes and the active one."),
    MethodSpec("cancel", "Cancel", ("id",), (), t.CancelResult,
               "Stops a request in flight on this connection by its id (or give its Call)."),
    MethodSpec("inspect", "Inspect", ("object",), ("density",), t.InspectResult,
               "Mesh report: validation, mass properties and convex hull, in W."),
    MethodSpec("decompose", "Decompose", ("object",), _DECOMPOSITION_OPTIONS + ("output", "export"),
               t.DecomposeResult, "Object decomposition (acd, iad, exact); `lambda_=` for the ACD lambda."),
    MethodSpec("grasp_plan", "GraspPlan", ("object",),
               ("end_effector", "robot", "hand", "obstacles", "max_grasps", "friction", "cone_edges", "seed",
                "threads", "frames", "spread_steps", "standoff_steps", "stability", "clearance_weight", "density",
                "quality_metric", "robot_attempts", "decomposition", "world"),
               t.GraspPlanResult, "Grasps of a free hand on any object, or of a scene robot on a scene object."),
    MethodSpec("plan_path", "PlanPath", ("robot", "goal"),
               ("start", "planner", "time_limit", "resolution", "seed", "simplify", "object_poses", "attach",
                "approach", "world"),
               t.PlanPathResult, "A collision-free path of one scene robot."),
    MethodSpec("pick_place", "PickPlace", ("robot", "object", "place"),
               ("planner", "time_limit", "seed", "resolution", "approach_distance", "lift_height", "max_grasps",
                "place_candidates", "allow_regrasp", "object_poses", "decomposition", "world"),
               t.PickPlaceResult, "The pick-and-place task planner."),
    MethodSpec("hand_over", "HandOver", ("giver", "receiver", "object"),
               ("planner", "time_limit", "seed", "resolution", "approach_distance", "lift_height", "object_poses",
                "exchange_region", "allow_fallback", "decomposition", "world"),
               t.HandOverResult, "The hand-over task planner."),
    MethodSpec("load_scene", "LoadScene", (), ("file", "scene", "replace"), t.LoadSceneResult,
               "Loads a scene (exactly one of file= or scene=) and makes it the active one."),
    MethodSpec("update_scene", "UpdateScene", ("edits",), ("if_version",), t.UpdateSceneResult,
               "Edits the active scene atomically."),
    MethodSpec("unload_scene", "UnloadScene", ("name",), (), t.UnloadSceneResult, "Frees a loaded scene."),
)

BY_NAME: Dict[str, MethodSpec] = {m.name: m for m in METHODS}
BY_WIRE: Dict[str, MethodSpec] = {m.wire: m for m in METHODS}


def lookup(method: str) -> Optional[MethodSpec]:
    """The spec of `method`, a Python name ("grasp_plan") or a wire name ("GraspPlan"); None for
    another name (sent as is by Client.call)."""
    return BY_NAME.get(method) or BY_WIRE.get(method)


def _edit_distance(a: str, b: str) -> int:
    """Optimal-string-alignment Damerau-Levenshtein distance, ASCII case ignored."""
    a, b = a.lower(), b.lower()
    d = [[0] * (len(b) + 1) for _ in range(len(a) + 1)]
    for i in range(len(a) + 1):
        d[i][0] = i
    for j in range(len(b) + 1):
        d[0][j] = j
    for i in range(1, len(a) + 1):
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            d[i][j] = min(d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                d[i][j] = min(d[i][j], d[i - 2][j - 2] + 1)
    return d[len(a)][len(b)]


def closest(name: str, known: Sequence[str]) -> Optional[str]:
    """The known name closest to `name` by the server's rule (PROTOCOL.md, "Params"): at most
    max(2, len / 3) edits and fewer edits than either name has characters; None when none is."""
    best: Optional[str] = None
    best_d = 1 << 30
    for k in known:
        d = _edit_distance(name, k)
        if d <= max(2, len(k) // 3) and d < len(name) and d < len(k) and d < best_d:
            best, best_d = k, d
    return best


def _py_name(wire: str) -> str:
    for py, w in ALIASES.items():
        if w == wire:
            return py
    return wire


def build_params(spec: MethodSpec, args: Sequence[Any], kwargs: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """Checks a call of `spec` with positional `args` (its required params in order) and
    `kwargs`; returns (params as sent, envelope kwargs). None values count as absent (the
    protocol's rule for null). Raises TypeError for an unknown keyword (naming the closest known
    one), a param given twice, too many positional arguments or a missing required param."""
    known_py = [_py_name(p) for p in spec.params] + list(ENVELOPE_KWARGS)
    if len(args) > len(spec.required):
        raise TypeError(f"{spec.name}() takes at most {len(spec.required)} positional argument"
                        f"{'' if len(spec.required) == 1 else 's'} ({', '.join(spec.required) or 'none'}), "
                        f"got {len(args)}")
    params: Dict[str, Any] = {}
    envelope: Dict[str, Any] = {}
    for name, value in zip(spec.required, args):
        params[name] = value
    for key, value in kwargs.items():
        if key in ENVELOPE_KWARGS:
            envelope[key] = value
            continue
        wire = ALIASES.get(key, key)
        if wire not in spec.params:
            close = closest(key, known_py)
            hint = f"; did you mean {close}?" if close else f" (known: {', '.join(known_py)})"
            raise TypeError(f"{spec.name}() got an unexpected keyword argument '{key}'{hint}")
        if wire in params:
            raise TypeError(f"{spec.name}() got multiple values for argument '{key}'")
        params[wire] = value
    params = {k: v for k, v in params.items() if v is not None}
    missing = [_py_name(r) for r in spec.required if r not in params]
    if missing:
        raise TypeError(f"{spec.name}() missing required argument{'s' if len(missing) > 1 else ''}: "
                        + ", ".join(f"'{m}'" for m in missing))
    return params, envelope


def signature(spec: MethodSpec) -> inspect.Signature:
    """The Python signature of a generated method (for help() and IDEs)."""
    P = inspect.Parameter
    ps = [P("self", P.POSITIONAL_OR_KEYWORD)]
    ps += [P(_py_name(r), P.POSITIONAL_OR_KEYWORD) for r in spec.required]
    ps += [P(_py_name(o), P.KEYWORD_ONLY, default=None) for o in spec.optional]
    ps += [P("timeout_ms", P.KEYWORD_ONLY, default=None),
           P("on_progress", P.KEYWORD_ONLY, default=None, annotation=Optional[Callable[[t.Progress], None]])]
    return inspect.Signature(ps, return_annotation=spec.result)


def docstring(spec: MethodSpec, asynchronous: bool) -> str:
    """The docstring of a generated method."""
    params = ", ".join(_py_name(p) for p in spec.params) or "none"
    verb = "Awaits" if asynchronous else "Sends"
    return (f"{spec.wire}: {spec.doc}\n\n"
            f"{verb} a {spec.wire} request and returns imap.{spec.result.__name__}; raises imap.RpcError "
            f"for an error reply.\nParams (protocol/PROTOCOL.md, \"{spec.wire}\"): {params}.\n"
            f"Also: timeout_ms (the server-side deadline [ms]), on_progress (callable(imap.Progress)).")
