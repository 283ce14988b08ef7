"""imap: the Python client of imapd, the IMAP grasp and manipulation planning server.

    import imap
    with imap.Client("127.0.0.1", 7070) as c:
        print(c.status().scene.name)
        plan = c.grasp_plan(object={"shape": "mug"}, max_grasps=3)
        print([g.quality.total for g in plan.grasps])

imap.Client (threads) and imap.AsyncClient (asyncio) have one method per server method
(status, scenes, cancel, inspect, decompose, grasp_plan, plan_path, pick_place, hand_over,
load_scene, update_scene, unload_scene), taking the params of protocol/PROTOCOL.md as keyword
arguments and returning the dataclasses of imap.types; error replies raise imap.RpcError
(`code`, `name`, `message`, `data`). Standard library only; numpy is used when importable.
"""

from .aio import AsyncCall, AsyncClient
from .client import Call, Client
from .errors import ConnectionClosed, ErrorCode, RpcError, error_name
from .methods import METHODS
from .types import (HAVE_NUMPY, BoundingBox, CancelResult, Contact, DecomposeResult, Exchange, ExportedFile,
                    Grasp, GraspObject, GraspPlanResult, GraspQuality, HandOverResult, HeldGrasp, InspectResult,
                    LoadSceneResult, Motion, Part, Path, PickPlaceResult, Placement, PlanPathResult, Pose,
                    Progress, Quaternion, SceneInfo, ScenesResult, StatusResult, TaskResult, TraceEntry, TreeNode,
                    UnloadSceneResult, UpdateSceneResult, Warning, World, WorldAttachment, WorldObject, WorldRobot)

__version__ = "0.1.0"

__all__ = [
    "AsyncCall", "AsyncClient", "Call", "Client", "ConnectionClosed", "ErrorCode", "RpcError", "error_name",
    "METHODS", "HAVE_NUMPY", "BoundingBox", "CancelResult", "Contact", "DecomposeResult", "Exchange",
    "ExportedFile", "Grasp", "GraspObject", "GraspPlanResult", "GraspQuality", "HandOverResult", "HeldGrasp",
    "InspectResult", "LoadSceneResult", "Motion", "Part", "Path", "PickPlaceResult", "Placement", "PlanPathResult",
    "Pose", "Progress", "Quaternion", "SceneInfo", "ScenesResult", "StatusResult", "TaskResult", "TraceEntry",
    "TreeNode", "UnloadSceneResult", "UpdateSceneResult", "World", "WorldAttachment", "WorldObject", "WorldRobot",
]
