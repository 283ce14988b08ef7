"""Dataclasses of the imap/1 wire types and method results, mirroring protocol/types/*.h.

Units are SI (m, kg, s, rad); points and poses are in the world frame W (protocol/PROTOCOL.md,
"Common wire types"). Results are decoded leniently: a member a newer server adds is ignored
(every result keeps the whole reply in `raw`), a member it leaves out takes the field's default.
Nested statistics whose members vary (`stats`) stay plain dicts.

numpy is optional: `waypoints_array()` returns a numpy array when numpy is importable and
raises ImportError otherwise; numpy arrays and scalars given as request values are sent as
JSON lists and numbers.
"""

from __future__ import annotations

import base64
import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

try:  # optional
    import numpy as _np  # type: ignore
except ImportError:  # pragma: no cover - depends on the machine
    _np = None

HAVE_NUMPY = _np is not None
"""True when numpy is importable (then `waypoints_array()` works)."""


def _array(rows: Any) -> Any:
    if _np is None:
        raise ImportError("numpy is not installed: use the lists (e.g. .waypoints) instead")
    return _np.asarray(rows, dtype=float)


# ---------------------------------------------------------------- encoding and decoding


def to_wire(value: Any) -> Any:
    """`value` as JSON-ready data: dataclasses by their `to_json()` (or their fields, None ones
    left out), tuples as lists, numpy arrays and scalars as lists and numbers, dict values and
    list items recursively."""
    if hasattr(value, "to_json") and dataclasses.is_dataclass(value):
        return value.to_json()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_wire(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name != "raw" and getattr(value, f.name) is not None}
    if isinstance(value, dict):
        return {str(k): to_wire(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_wire(v) for v in value]
    if _np is not None:
        if isinstance(value, _np.ndarray):
            return value.tolist()
        if isinstance(value, _np.generic):
            return value.item()
    return value


_HINTS: Dict[type, Dict[str, Any]] = {}


def _hints(cls: type) -> Dict[str, Any]:
    h = _HINTS.get(cls)
    if h is None:
        h = typing.get_type_hints(cls)
        _HINTS[cls] = h
    return h


def _convert(tp: Any, value: Any) -> Any:
    if value is None:
        return None
    origin = typing.get_origin(tp)
    if origin is typing.Union:  # Optional[X]
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return _convert(args[0], value) if len(args) == 1 else value
    if origin in (list, List):
        (item,) = typing.get_args(tp) or (Any,)
        return [_convert(item, v) for v in value] if isinstance(value, list) else value
    if origin in (dict, Dict):
        args = typing.get_args(tp)
        item = args[1] if len(args) == 2 else Any
        return {k: _convert(item, v) for k, v in value.items()} if isinstance(value, dict) else value
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return decode(tp, value) if isinstance(value, dict) else value
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


T = typing.TypeVar("T")


def decode(cls: typing.Type[T], obj: Dict[str, Any]) -> T:
    """An instance of dataclass `cls` from the JSON object `obj`: known members converted by the
    field types (nested dataclasses, lists, dicts, Optional), unknown ones ignored, missing ones
    at their defaults; a `raw` field receives `obj` itself. A class may rename wire members with
    a `_WIRE` dict {field: member}."""
    hints = _hints(cls)
    wire = getattr(cls, "_WIRE", {})
    kwargs: Dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name == "raw":
            kwargs["raw"] = obj
            continue
        key = wire.get(f.name, f.name)
        if key in obj:
            kwargs[f.name] = _convert(hints[f.name], obj[key])
    return cls(**kwargs)


def _raw() -> Any:
    return field(default_factory=dict, repr=False, compare=False)


# ---------------------------------------------------------------- common wire types


@dataclass
class Quaternion:
    """A unit quaternion (x, y, z, w); the identity by default."""
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    w: float = 1.0

    def to_json(self) -> Dict[str, float]:
        """The wire form (JSON-ready)."""
        return {"x": self.x, "y": self.y, "z": self.z, "w": self.w}


@dataclass
class Pose:
    """X_WB: the pose of a body B in the world frame W; `position` [m], `orientation` a unit
    quaternion. Pose() is the identity."""
    position: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    orientation: Quaternion = field(default_factory=Quaternion)

    def to_json(self) -> Dict[str, Any]:
        """The wire form (JSON-ready)."""
        return {"position": [float(v) for v in to_wire(self.position)], "orientation": self.orientation.to_json()}


@dataclass
class Warning:
    """A warning about a world (PROTOCOL.md, "Warnings"): `kind` ("robot_in_collision",
    "joint_outside_limits", "object_floating", ...) and `message` in words."""
    kind: str = ""
    message: str = ""


@dataclass
class WorldRobot:
    """A robot of a world: its configuration {joint: value} [m or rad] (a subset in a request)."""
    configuration: Dict[str, float] = field(default_factory=dict)

    def to_json(self) -> Dict[str, Any]:
        """The wire form (JSON-ready)."""
        return {"configuration": to_wire(self.configuration)}


@dataclass
class WorldObject:
    """A movable object of a world: its pose X_WO."""
    pose: Pose = field(default_factory=Pose)

    def to_json(self) -> Dict[str, Any]:
        """The wire form (JSON-ready)."""
        return {"pose": self.pose.to_json()}


@dataclass
class WorldAttachment:
    """An object held by `robot`'s `link` (None: the tool link) at `X_LO`, the object frame in
    the link frame (None: where it is)."""
    robot: str = ""
    link: Optional[str] = None
    X_LO: Optional[Pose] = None

    def to_json(self) -> Dict[str, Any]:
        """The wire form (JSON-ready)."""
        out: Dict[str, Any] = {"robot": self.robot}
        if self.link is not None:
            out["link"] = self.link
        if self.X_LO is not None:
            out["X_LO"] = self.X_LO.to_json()
        return out


@dataclass
class World:
    """The caller's world (PROTOCOL.md, "The caller's world"): robots' configurations, movable
    objects' poses and attachments (an attachment None detaches the object). A planning
    method's `final_world` is complete: pass it as the next request's `world=` or apply it with
    `update_scene(edits=[{"op": "set_world", "world": final_world}])`."""
    robots: Dict[str, WorldRobot] = field(default_factory=dict)
    objects: Dict[str, WorldObject] = field(default_factory=dict)
    attached: Dict[str, Optional[WorldAttachment]] = field(default_factory=dict)

    def to_json(self) -> Dict[str, Any]:
        """The wire form (JSON-ready)."""
        out: Dict[str, Any] = {}
        if self.robots:
            out["robots"] = {k: v.to_json() for k, v in self.robots.items()}
        if self.objects:
            out["objects"] = {k: v.to_json() for k, v in self.objects.items()}
        if self.attached:
            out["attached"] = {k: (None if v is None else v.to_json()) for k, v in self.attached.items()}
        return out

    def configuration(self, robot: str) -> Dict[str, float]:
        """The configuration of `robot` ({} when the world does not give it)."""
        r = self.robots.get(robot)
        return dict(r.configuration) if r else {}


@dataclass
class Progress:
    """A Progress notification (PROTOCOL.md, "Progress notifications") of request `id`: the
    phase `state`, `fraction` done in [0, 1] (never decreasing), a human `message`, and
    `elapsed_ms` since the request arrived."""
    id: Any = None
    state: str = ""
    fraction: float = 0.0
    message: str = ""
    elapsed_ms: float = 0.0


# ---------------------------------------------------------------- Status, Scenes, scenes


@dataclass
class QueueStatus:
    """The planning queue: `queued` (waiting), `active` (running), `limit` (--queue-limit)."""
    queued: int = 0
    active: int = 0
    limit: int = 0


@dataclass
class RequestCounts:
    """Requests of every connection: `in_flight` (not yet answered) and `total` (since the start)."""
    in_flight: int = 0
    total: int = 0


@dataclass
class SceneSummary:
    """The active scene of Status: `name` (None without a scene), `source` (its file or
    "<request>"), robot, movable object and support names in scene order."""
    name: Optional[str] = None
    source: Optional[str] = None
    robots: List[str] = field(default_factory=list)
    objects: List[str] = field(default_factory=list)
    supports: List[str] = field(default_factory=list)


@dataclass
class RoadmapStatus:
    """A warm roadmap: `robot`, `state` ("queued", "building", "ready", "failed", "stopped",
    "disabled"), `progress` in [0, 1], `source` ("cache", "built" or ""), `message`, `seconds`
    (load or build time) and the graph's counts."""
    robot: str = ""
    state: str = ""
    progress: float = 0.0
    source: str = ""
    message: str = ""
    seconds: float = 0.0
    nodes: int = 0
    edges: int = 0
    components: int = 0
    guards: int = 0
    revalidated_edges: int = 0
    invalidated_edges: int = 0


@dataclass
class CacheFolder:
    """A cache folder: `dir`, `writable`, `reason` (the last failure or "")."""
    dir: str = ""
    writable: bool = True
    reason: str = ""


@dataclass
class CacheStatus:
    """`writable` (every folder), `folders`, `reason` (the first unwritable folder's, else None)."""
    writable: bool = True
    folders: List[CacheFolder] = field(default_factory=list)
    reason: Optional[str] = None


@dataclass
class StatusResult:
    """Status: server version, protocol ("imap/1"), uptime [s], workers, queue, connections,
    requests, offered `methods` (sorted), the active `scene`, its `roadmaps`, `cache` folders,
    `roadmap_builds` and `scene_version` (None without a scene)."""
    version: str = ""
    protocol: str = ""
    uptime_s: float = 0.0
    workers: int = 0
    queue: QueueStatus = field(default_factory=QueueStatus)
    connections: int = 0
    requests: RequestCounts = field(default_factory=RequestCounts)
    methods: List[str] = field(default_factory=list)
    scene: SceneSummary = field(default_factory=SceneSummary)
    roadmaps: List[RoadmapStatus] = field(default_factory=list)
    cache: CacheStatus = field(default_factory=CacheStatus)
    roadmap_builds: int = 0
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


@dataclass
class SceneInfo:
    """A loaded scene: `name`, `source`, `active`, robot, movable object and support names and
    its `version`."""
    name: str = ""
    source: str = ""
    active: bool = False
    robots: List[str] = field(default_factory=list)
    objects: List[str] = field(default_factory=list)
    supports: List[str] = field(default_factory=list)
    version: int = 1


@dataclass
class ScenesResult:
    """Scenes: the `active` scene's name (None when none is loaded) and every loaded scene,
    oldest first."""
    active: Optional[str] = None
    scenes: List[SceneInfo] = field(default_factory=list)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


@dataclass
class LoadSceneResult:
    """LoadScene: the scene loaded (now active) by name, its contents, `version`, the
    `warnings` of its world and `stats` {elapsed_ms}."""
    name: str = ""
    source: str = ""
    active: bool = True
    robots: List[str] = field(default_factory=list)
    objects: List[str] = field(default_factory=list)
    supports: List[str] = field(default_factory=list)
    version: int = 1
    warnings: List[Warning] = field(default_factory=list)
    stats: Dict[str, Any] = field(default_factory=dict)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


@dataclass
class UpdateSceneResult:
    """UpdateScene: the `scene` edited, its new `version`, the `warnings` of its world after the
    edits and `rebuild` (static geometry changed: the roadmaps are rebuilt)."""
    scene: str = ""
    version: int = 0
    warnings: List[Warning] = field(default_factory=list)
    rebuild: bool = False
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


@dataclass
class UnloadSceneResult:
    """UnloadScene: the scene `unloaded` and the `active` one now (None when none is left)."""
    unloaded: str = ""
    active: Optional[str] = None
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


@dataclass
class CancelResult:
    """Cancel: `cancelled` (always True) and the `id` of the request stopped."""
    cancelled: bool = False
    id: Any = None
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


# ---------------------------------------------------------------- Inspect


@dataclass
class BoundingBox:
    """An axis-aligned box in W [m]."""
    min: List[float] = field(default_factory=list)
    max: List[float] = field(default_factory=list)


@dataclass
class InspectResult:
    """Inspect: validation (closed, oriented, outward, components, genus), counts, `bbox`,
    volumes [m^3], `density` [kg/m^3], mass properties in W (None unless a closed outward
    solid), `hull_volume`, `issues` in words, `source` and stage times `stats` [ms]."""
    closed: bool = False
    oriented: bool = False
    outward: bool = False
    components: int = 0
    genus: Optional[int] = None
    triangles: int = 0
    vertices: int = 0
    bbox: BoundingBox = field(default_factory=BoundingBox)
    signed_volume: float = 0.0
    density: float = 0.0
    volume: Optional[float] = None
    mass: Optional[float] = None
    center_of_mass: Optional[List[float]] = None
    inertia: Optional[List[List[float]]] = None
    principal_moments: Optional[List[float]] = None
    principal_axes: Optional[List[List[float]]] = None
    hull_volume: float = 0.0
    issues: List[str] = field(default_factory=list)
    source: str = ""
    stats: Dict[str, float] = field(default_factory=dict)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


# ---------------------------------------------------------------- GraspPlan


@dataclass
class Contact:
    """A contact of a grasp: `point`, `normal` (unit, inward), `tangent`, all in W; `face`
    (the mesh triangle)."""
    point: List[float] = field(default_factory=list)
    normal: List[float] = field(default_factory=list)
    tangent: List[float] = field(default_factory=list)
    face: int = 0


@dataclass
class GraspQuality:
    """`total = epsilon * (1 - stability_penalty) + clearance_term`; `clearance` [m] the hand's
    distance to the obstacles when finite (else None)."""
    epsilon: float = 0.0
    stability_penalty: float = 0.0
    clearance_term: float = 0.0
    total: float = 0.0
    clearance: Optional[float] = None


@dataclass
class Grasp:
    """A grasp of GraspPlan, in W: `quality`, `contacts`, `fingertips` (centres), the grasp
    `frame` G, the `hand_pose` H, `hand_joints` {joint: value}, its `candidate` frame; with a
    decomposition its `component` (tree node); with a robot `robot_configuration` (every
    joint), `tool_pose` (tool frame T in W) and `fingertip_gap` [m]."""
    quality: GraspQuality = field(default_factory=GraspQuality)
    contacts: List[Contact] = field(default_factory=list)
    fingertips: List[List[float]] = field(default_factory=list)
    frame: Pose = field(default_factory=Pose)
    hand_pose: Pose = field(default_factory=Pose)
    hand_joints: Dict[str, float] = field(default_factory=dict)
    candidate: int = 0
    component: Optional[int] = None
    robot_configuration: Optional[Dict[str, float]] = None
    tool_pose: Optional[Pose] = None
    fingertip_gap: Optional[float] = None


@dataclass
class GraspObject:
    """The object grasped: `pose` X_WO, `center_of_mass` in W, `torque_scale` [1/m],
    `mass_approximate` (not a closed solid), `source` (free hand) or `name` (with a robot)."""
    pose: Pose = field(default_factory=Pose)
    center_of_mass: List[float] = field(default_factory=list)
    torque_scale: float = 0.0
    mass_approximate: bool = False
    source: Optional[str] = None
    name: Optional[str] = None


@dataclass
class GraspPlanResult:
    """GraspPlan: the `grasps`, best first, and the `friction`, `cone_edges`, `quality_metric`
    they were computed with; `end_effector`, `robot` (with a robot), the `object`, the
    `decomposition` summary (with one, a dict), `warnings` and `stats` (a dict: counts, stage
    times [ms], `rejected` {reason: count}, `robot` with a robot)."""
    friction: float = 0.0
    cone_edges: int = 0
    quality_metric: str = ""
    grasps: List[Grasp] = field(default_factory=list)
    robot: Optional[str] = None
    end_effector: str = ""
    object: GraspObject = field(default_factory=GraspObject)
    decomposition: Optional[Dict[str, Any]] = None
    warnings: List[Warning] = field(default_factory=list)
    stats: Dict[str, Any] = field(default_factory=dict)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


# ---------------------------------------------------------------- Decompose


@dataclass
class Part:
    """A part of a decomposition: volumes [m^3], `concavity` [m] (0 when convex), `triangles`,
    its leaf `node` in the tree, its `partition`, and its `mesh` {vertices, triangles} in W with
    output "inline"."""
    volume: float = 0.0
    hull_volume: float = 0.0
    concavity: float = 0.0
    triangles: int = 0
    node: int = -1
    partition: int = 0
    mesh: Optional[Dict[str, Any]] = None


@dataclass
class TreeNode:
    """A node of the decomposition tree (node 0 is the input): `parent` (-1 for the root),
    `children`, `part` (index into parts for a leaf, else -1), `partition`, `depth`, `volume`
    [m^3], `concavity` [m], `triangles`, and `cut` {plane, section_area, notch?} when cut."""
    parent: int = -1
    children: List[int] = field(default_factory=list)
    part: int = -1
    partition: int = 0
    depth: int = 0
    volume: float = 0.0
    concavity: float = 0.0
    triangles: int = 0
    cut: Optional[Dict[str, Any]] = None


@dataclass
class ExportedFile:
    """A file of Decompose's `export`: `name`, the `part` it holds (or `parts`, their number,
    for a single GLB) and `data`, the file's bytes (decoded from the wire's base64)."""
    name: str = ""
    part: Optional[int] = None
    parts: Optional[int] = None
    base64: str = field(default="", repr=False)

    @property
    def data(self) -> bytes:
        """The file's bytes."""
        return base64.b64decode(self.base64)


@dataclass
class DecomposeResult:
    """Decompose: the `method` run, `stop_reason`, `partitions`, the `parts`, the `tree`,
    `stats` (a dict), `repaired` (the repairs, when the input was repaired), `source` and the
    exported `files` (with export)."""
    method: str = ""
    stop_reason: str = ""
    partitions: int = 1
    parts: List[Part] = field(default_factory=list)
    tree: List[TreeNode] = field(default_factory=list)
    stats: Dict[str, Any] = field(default_factory=dict)
    repaired: Optional[List[str]] = None
    source: str = ""
    files: Optional[List[ExportedFile]] = None
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()


# ---------------------------------------------------------------- PlanPath and the task planners


@dataclass
class PlanPathResult:
    """PlanPath: a path (the protocol has no timing: waypoints joined by straight, checked local
    paths) of `robot`: `waypoints`, full configurations in `joint_names` order (the first the
    start, the last the goal), its `length` (m + rad), the `planner` used and the one that
    `solved_by`, the object `attached` (None for none), the `final_world` at the goal, the
    `warnings` of the request's world and `stats` (a dict, with `roadmap`)."""
    robot: str = ""
    planner: str = ""
    solved_by: str = ""
    joint_names: List[str] = field(default_factory=list)
    waypoints: List[List[float]] = field(default_factory=list)
    length: float = 0.0
    attached: Optional[str] = None
    final_world: World = field(default_factory=World)
    warnings: List[Warning] = field(default_factory=list)
    stats: Dict[str, Any] = field(default_factory=dict)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()

    def waypoints_array(self) -> Any:
        """The waypoints as a numpy array (waypoints x joints); ImportError without numpy."""
        return _array(self.waypoints)

    def configurations(self) -> List[Dict[str, float]]:
        """The waypoints as {joint: value} dicts."""
        return [dict(zip(self.joint_names, w)) for w in self.waypoints]


Path = PlanPathResult
"""PlanPath's result is a path (no timing); `Path` is its short name."""


@dataclass
class Motion:
    """A motion of a task plan, in execution order: `type` ("transit", "approach", "lift",
    "transfer", "lower", "release", "retreat"), the `robot` that moves, the `object` (None for
    none), the `grasp` id (-1 for none), `solved_by` (transit, transfer), `support` (lift,
    lower), `length` (m + rad) and `waypoints` (full configurations in the robot's joint order)."""
    type: str = ""
    robot: str = ""
    object: Optional[str] = None
    grasp: int = -1
    solved_by: Optional[str] = None
    support: Optional[str] = None
    length: float = 0.0
    waypoints: List[List[float]] = field(default_factory=list)

    def waypoints_array(self) -> Any:
        """The waypoints as a numpy array; ImportError without numpy."""
        return _array(self.waypoints)


@dataclass
class HeldGrasp:
    """A grasp a task uses: `id`, `robot`, `tool_in_object` (X_OT), `approach` (unit, in T) and
    `hand` (the finger joints closed on the object)."""
    id: int = 0
    robot: str = ""
    tool_in_object: Pose = field(default_factory=Pose)
    approach: List[float] = field(default_factory=list)
    hand: Dict[str, float] = field(default_factory=dict)


@dataclass
class TraceEntry:
    """A state of the task controller: `state`, `operator`, `flag`, `duration_ms`, `reason`
    (empty on success)."""
    state: str = ""
    operator: str = ""
    flag: str = ""
    duration_ms: float = 0.0
    reason: str = ""


@dataclass
class Placement:
    """A stable placement of a pick-and-place: `role` ("pick", "intermediate", "place"),
    `pose` X_WO, `support` (None for none)."""
    role: str = ""
    pose: Pose = field(default_factory=Pose)
    support: Optional[str] = None


@dataclass
class TaskResult:
    """What PickPlace and HandOver share: the `object`, the `motions` in execution order, the
    controller's `trace`, `final_object_pose`, the complete `final_world` (pass it on as the next
    request's world), `warnings` and `stats` (a dict)."""
    object: str = ""
    motions: List[Motion] = field(default_factory=list)
    trace: List[TraceEntry] = field(default_factory=list)
    final_object_pose: Pose = field(default_factory=Pose)
    final_world: World = field(default_factory=World)
    warnings: List[Warning] = field(default_factory=list)
    stats: Dict[str, Any] = field(default_factory=dict)
    scene_version: Optional[int] = None
    raw: Dict[str, Any] = _raw()

    def duration_ms(self) -> float:
        """The planning time of the trace's states [ms]."""
        return sum(t.duration_ms for t in self.trace)


@dataclass
class PickPlaceResult(TaskResult):
    """PickPlace: also the `robot`, `joint_names` (the waypoints' order), the `grasps` the motions
    use, the `placements`, `intermediate_placements` (regrasps) and `final_support`."""
    robot: str = ""
    joint_names: List[str] = field(default_factory=list)
    grasps: List[HeldGrasp] = field(default_factory=list)
    placements: List[Placement] = field(default_factory=list)
    intermediate_placements: int = 0
    final_support: Optional[str] = None


@dataclass
class Exchange:
    """A hand-over's exchange: the object's pose X_WO and both robots' full configurations."""
    object_pose: Pose = field(default_factory=Pose)
    giver_configuration: Dict[str, float] = field(default_factory=dict)
    receiver_configuration: Dict[str, float] = field(default_factory=dict)


@dataclass
class HandOverResult(TaskResult):
    """HandOver: also `giver`, `receiver`, per robot `joint_names`, `fallback` (no double grasp:
    placed next to the receiver instead), both grasps, the `exchange` and its `exchange_source`
    ("learnt" or "cache"; None for a fallback), and for a fallback `fallback_reason`,
    `receiver_configuration`, `final_support`."""
    giver: str = ""
    receiver: str = ""
    joint_names: Dict[str, List[str]] = field(default_factory=dict)
    fallback: bool = False
    giver_grasp: HeldGrasp = field(default_factory=HeldGrasp)
    receiver_grasp: HeldGrasp = field(default_factory=HeldGrasp)
    exchange: Optional[Exchange] = None
    exchange_source: Optional[str] = None
    fallback_reason: Optional[str] = None
    receiver_configuration: Optional[Dict[str, float]] = None
    final_support: Optional[str] = None
