"""The Python client (clients/python, package imap) against a live imapd: typed results of every
method, error codes, strict keyword params (checked against the server's own lists), pipelining
from threads, cancellation, deadlines, progress callbacks, auth, reconnection, and the asyncio
client."""

from __future__ import annotations

import asyncio
import os
import re
import signal
import subprocess
import sys
import threading
import time
import unittest

from imapd_process import PACKAGE_DIR, TIME_SCALE, Imapd, ImapdSuite

import imap
from imap import methods

# Runs for many seconds uncancelled (tests/e2e/e2e_cancel_test.cpp, DecomposeAcd).
HEAVY_DECOMPOSE = dict(object={"shape": "torus", "params": {"major_segments": 128, "minor_segments": 64}},
                       method="acd", lambda_=1e-6, max_parts=4096, output="summary")

TINY_SCENE = {"name": "tiny", "environment": [{"name": "floor", "box": [2, 2, 0.02]}], "supports": [],
              "objects": [{"name": "cube", "box": [0.1, 0.1, 0.1], "pose": {"xyz": [0, 0, 0.5]}}], "robots": []}


def box(sx: float, sy: float, sz: float) -> dict:
    return {"shape": "box", "params": {"sx": sx, "sy": sy, "sz": sz}}


def wait_until(predicate, timeout: float) -> bool:
    until = time.monotonic() + timeout
    while time.monotonic() < until:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


class ServerTest(ImapdSuite, unittest.TestCase):
    """One imapd (default scene) for the suite; a fresh client per test."""

    def setUp(self) -> None:
        self.client = imap.Client("127.0.0.1", self.server.port, timeout=120)

    def tearDown(self) -> None:
        self.client.close()


class TypedMethodsTest(ServerTest):
    def test_status_reports_the_default_scene_and_offers_exactly_the_clients_methods(self) -> None:
        s = self.client.status()
        self.assertIsInstance(s, imap.StatusResult)
        self.assertEqual(s.protocol, "imap/1")
        self.assertEqual(s.scene.name, "default")
        self.assertIn("jido", s.scene.robots)
        self.assertIsInstance(s.queue, imap.types.QueueStatus)
        self.assertGreaterEqual(s.requests.total, 1)
        self.assertEqual(sorted(s.methods), sorted(spec.wire for spec in imap.METHODS))
        self.assertEqual(s.scene_version, 1)
        self.assertEqual(s.raw["scene"]["name"], "default")

    def test_every_methods_params_are_the_ones_the_server_accepts(self) -> None:
        for spec in imap.METHODS:
            with self.subTest(method=spec.wire):
                with self.assertRaises(imap.RpcError) as ctx:
                    self.client.call(spec.wire, {"zzzzzzzzzzzzzzzz": 1})
                self.assertEqual(ctx.exception.code, imap.ErrorCode.INVALID_PARAMS)
                m = re.search(r"\(known: ([^)]*)\)", ctx.exception.message)
                server_params = set(m.group(1).split(", ")) if m else set()
                self.assertEqual(server_params, set(spec.params), ctx.exception.message)

    def test_scenes_lists_the_active_scene(self) -> None:
        r = self.client.scenes()
        self.assertIsInstance(r, imap.ScenesResult)
        self.assertEqual(r.active, "default")
        self.assertEqual([s.name for s in r.scenes], ["default"])
        self.assertIsInstance(r.scenes[0], imap.SceneInfo)
        self.assertTrue(r.scenes[0].active)

    def test_inspect_returns_the_mass_properties_of_a_posed_box(self) -> None:
        obj = dict(box(1, 2, 3), pose=imap.Pose([1, 2, 3]))
        r = self.client.inspect(obj, density=2.0)
        self.assertIsInstance(r, imap.InspectResult)
        self.assertTrue(r.closed)
        self.assertAlmostEqual(r.volume, 6.0, places=9)
        self.assertAlmostEqual(r.mass, 12.0, places=9)
        self.assertEqual(r.center_of_mass, [1.0, 2.0, 3.0])
        self.assertEqual(r.bbox.min, [0.5, 1.0, 1.5])
        self.assertEqual(r.source, "shape:box")

    def test_grasp_plan_returns_grasps_best_first(self) -> None:
        r = self.client.grasp_plan(object={"shape": "mug"}, max_grasps=4, seed=1)
        self.assertIsInstance(r, imap.GraspPlanResult)
        self.assertEqual(r.end_effector, "gripper3")
        self.assertEqual(len(r.grasps), 4)
        self.assertIsInstance(r.grasps[0], imap.Grasp)
        self.assertIsInstance(r.grasps[0].frame, imap.Pose)
        self.assertEqual(len(r.grasps[0].contacts), 3)
        totals = [g.quality.total for g in r.grasps]
        self.assertEqual(totals, sorted(totals, reverse=True))
        self.assertGreater(totals[0], 0.0)
        self.assertIsNone(r.robot)

    def test_grasp_plan_with_a_robot_gives_its_configuration(self) -> None:
        r = self.client.grasp_plan(object={"scene_object": "glass"}, robot="jido", max_grasps=1)
        self.assertEqual(r.robot, "jido")
        self.assertEqual(r.object.name, "glass")
        g = r.grasps[0]
        self.assertIn("base_x", g.robot_configuration)
        self.assertIsInstance(g.tool_pose, imap.Pose)
        self.assertLessEqual(g.fingertip_gap, 1e-4)

    def test_decompose_sends_lambda_for_the_lambda_keyword(self) -> None:
        r = self.client.decompose(object={"shape": "lshape"}, lambda_=0.004, lambda_mode="absolute", output="summary")
        self.assertIsInstance(r, imap.DecomposeResult)
        self.assertEqual(r.stats["lambda"], 0.004)
        self.assertEqual(len(r.parts), 2)
        self.assertIsInstance(r.tree[0], imap.TreeNode)
        self.assertEqual(r.tree[0].parent, -1)

    def test_decompose_export_gives_the_files_bytes(self) -> None:
        r = self.client.decompose(object={"shape": "cube"}, method="exact", export={"format": "stl"})
        self.assertEqual(len(r.files), 1)
        self.assertIsInstance(r.files[0], imap.ExportedFile)
        data = r.files[0].data
        self.assertEqual(len(data), 84 + 50 * r.parts[0].triangles)  # binary STL

    def test_plan_path_final_world_starts_the_next_plan_where_this_one_ended(self) -> None:
        first = self.client.plan_path(robot="jido", goal={"base_x": 3.2, "base_y": 1.2}, planner="rrt_connect", seed=1)
        self.assertIsInstance(first, imap.PlanPathResult)
        self.assertIsInstance(first.final_world, imap.World)
        end = first.final_world.configuration("jido")
        self.assertAlmostEqual(end["base_x"], 3.2)
        self.assertEqual(first.configurations()[-1], end)
        second = self.client.plan_path(robot="jido", goal={"base_x": 2.6, "base_y": 1.0}, world=first.final_world,
                                       planner="rrt_connect", seed=1)
        self.assertEqual(second.waypoints[0], first.waypoints[-1])

    def test_waypoints_array_needs_numpy(self) -> None:
        p = self.client.plan_path(robot="jido", goal={"base_x": 3.0}, planner="rrt_connect", seed=1)
        if imap.HAVE_NUMPY:
            self.assertEqual(p.waypoints_array().shape, (len(p.waypoints), len(p.joint_names)))
        else:
            with self.assertRaises(ImportError):
                p.waypoints_array()

    def test_pick_place_returns_a_task_result_with_the_motions_in_order(self) -> None:
        r = self.client.pick_place(robot="jido", object="glass", place={"support": "kitchen_table"},
                                   planner="rrt_connect", seed=1)
        self.assertIsInstance(r, imap.PickPlaceResult)
        self.assertIsInstance(r, imap.TaskResult)
        self.assertEqual([m.type for m in r.motions],
                         ["transit", "approach", "lift", "transfer", "lower", "release", "retreat"])
        self.assertIsInstance(r.motions[0], imap.Motion)
        self.assertEqual(len(r.motions[0].waypoints[0]), len(r.joint_names))
        self.assertEqual(r.final_support, "kitchen_table")
        self.assertEqual(r.trace[0].state, "grasp_set")
        self.assertEqual(r.final_world.objects["glass"].pose, r.final_object_pose)

    def test_hand_over_returns_both_robots_motions(self) -> None:
        r = self.client.hand_over(giver="jido", receiver="jido2", object="glass", planner="rrt_connect", seed=1)
        self.assertIsInstance(r, imap.HandOverResult)
        self.assertEqual({m.robot for m in r.motions}, {"jido", "jido2"})
        self.assertEqual(set(r.joint_names), {"jido", "jido2"})
        if r.fallback:
            self.assertIsNone(r.exchange)
        else:
            self.assertIsInstance(r.exchange, imap.Exchange)
            self.assertIn(r.exchange_source, ("learnt", "cache"))


class SceneMethodsTest(unittest.TestCase):
    """LoadScene, UpdateScene and UnloadScene change the server's state: a server of their own."""

    def test_load_update_and_unload_a_scene(self) -> None:
        with Imapd() as server, imap.Client(port=server.port) as c:
            loaded = c.load_scene(scene=TINY_SCENE)
            self.assertIsInstance(loaded, imap.LoadSceneResult)
            self.assertEqual((loaded.name, loaded.objects, loaded.version), ("tiny", ["cube"], 1))
            self.assertEqual([w.kind for w in loaded.warnings], ["object_off_support"])
            self.assertIsInstance(loaded.warnings[0], imap.Warning)
            updated = c.update_scene(edits=[{"op": "move_object", "name": "cube",
                                             "pose": imap.Pose([0.5, 0.0, 0.06])}], if_version=1)
            self.assertIsInstance(updated, imap.UpdateSceneResult)
            self.assertEqual((updated.scene, updated.version, updated.rebuild), ("tiny", 2, False))
            with self.assertRaises(imap.RpcError) as ctx:
                c.update_scene(edits=[{"op": "remove_object", "name": "cube"}], if_version=1)
            self.assertEqual(ctx.exception.name, "version_conflict")
            unloaded = c.unload_scene("tiny")
            self.assertIsInstance(unloaded, imap.UnloadSceneResult)
            self.assertEqual((unloaded.unloaded, unloaded.active), ("tiny", "default"))
            self.assertEqual(c.status().scene.name, "default")


class ErrorsAndParamsTest(ServerTest):
    def test_an_error_reply_raises_rpc_error_with_its_code_name_and_data(self) -> None:
        with self.assertRaises(imap.RpcError) as ctx:
            self.client.inspect(object={"file": "objects/missing.stl"})
        e = ctx.exception
        self.assertEqual(e.code, -32007)
        self.assertEqual(e.code, imap.ErrorCode.NOT_FOUND)
        self.assertEqual(e.name, "not_found")
        self.assertEqual(e.method, "Inspect")
        self.assertIn("objects/missing.stl", e.message)
        self.assertEqual(e.scene_version, 1)

    def test_a_bad_param_value_is_answered_invalid_params_naming_the_field(self) -> None:
        with self.assertRaises(imap.RpcError) as ctx:
            self.client.inspect(object=box(1, 1, 1), density="x")
        self.assertEqual(ctx.exception.name, "invalid_params")
        self.assertIn("params.density", ctx.exception.message)

    def test_an_unknown_keyword_raises_type_error_naming_the_closest_param(self) -> None:
        with self.assertRaises(TypeError) as ctx:
            self.client.grasp_plan(object={"shape": "mug"}, max_grasp=3)
        self.assertIn("'max_grasp'", str(ctx.exception))
        self.assertIn("did you mean max_grasps?", str(ctx.exception))
        self.assertEqual(self.client.in_flight(), 0)

    def test_an_unknown_keyword_far_from_every_param_lists_the_known_ones(self) -> None:
        with self.assertRaises(TypeError) as ctx:
            self.client.inspect(object=box(1, 1, 1), colour="red")
        self.assertIn("known: object, density, timeout_ms, on_progress", str(ctx.exception))

    def test_a_missing_required_param_raises_type_error(self) -> None:
        with self.assertRaises(TypeError) as ctx:
            self.client.plan_path(robot="jido")
        self.assertIn("'goal'", str(ctx.exception))

    def test_none_values_are_left_out(self) -> None:
        r = self.client.inspect(object=box(1, 1, 1), density=None)
        self.assertEqual(r.density, 1.0)

    def test_an_unknown_method_name_is_answered_method_not_found_by_call(self) -> None:
        with self.assertRaises(imap.RpcError) as ctx:
            self.client.call("Teleport", {})
        self.assertEqual(ctx.exception.name, "method_not_found")
        with self.assertRaises(TypeError):
            self.client.start("teleport")


class ConcurrencyTest(ServerTest):
    def test_threads_sharing_a_client_get_their_own_replies(self) -> None:
        results: dict = {}
        errors: list = []

        def worker(k: int) -> None:
            try:
                for j in range(3):
                    side = 0.1 * (k + 1) + 0.01 * j
                    results[(k, j)] = (side, self.client.inspect(object=box(side, side, side)).volume)
            except Exception as e:  # reported below
                errors.append(e)

        threads = [threading.Thread(target=worker, args=(k,)) for k in range(8)]
        for th in threads:
            th.start()
        for th in threads:
            th.join(120)
        self.assertEqual(errors, [])
        self.assertEqual(len(results), 24)
        for side, volume in results.values():
            self.assertAlmostEqual(volume, side ** 3, places=12)

    def test_a_quick_request_is_answered_while_a_long_one_runs(self) -> None:
        heavy = self.client.start("decompose", **HEAVY_DECOMPOSE)
        status = self.client.start("status")
        self.assertEqual(status.result(10).scene.name, "default")
        self.assertFalse(heavy.done())
        self.assertTrue(heavy.cancel())
        with self.assertRaises(imap.RpcError) as ctx:
            heavy.result(10)
        self.assertEqual(ctx.exception.code, imap.ErrorCode.CANCELLED)

    def test_cancel_from_another_thread_stops_a_blocking_call(self) -> None:
        started = threading.Event()
        outcome: dict = {}

        def run() -> None:
            call = self.client.start("decompose", **HEAVY_DECOMPOSE)
            outcome["call"] = call
            started.set()
            try:
                call.result(60)
            except imap.RpcError as e:
                outcome["error"] = e

        th = threading.Thread(target=run)
        th.start()
        self.assertTrue(started.wait(10))
        time.sleep(0.3)
        t0 = time.monotonic()
        ack = self.client.cancel(outcome["call"])
        self.assertIsInstance(ack, imap.CancelResult)
        self.assertEqual((ack.cancelled, ack.id), (True, outcome["call"].id))
        th.join(30)
        self.assertLess(time.monotonic() - t0, 5.0 * TIME_SCALE)
        self.assertEqual(outcome["error"].name, "cancelled")
        self.assertEqual(outcome["error"].data["reason"], "cancelled")

    def test_cancelling_a_finished_call_says_so(self) -> None:
        call = self.client.start("status")
        call.result(10)
        self.assertFalse(call.cancel())
        with self.assertRaises(imap.RpcError) as ctx:
            self.client.cancel(call.id)
        self.assertEqual(ctx.exception.code, imap.ErrorCode.NOT_FOUND)

    def test_a_call_past_the_client_timeout_is_cancelled_on_the_server(self) -> None:
        quick = imap.Client(port=self.server.port, timeout=0.3)
        try:
            t0 = time.monotonic()
            with self.assertRaises(TimeoutError):
                quick.decompose(**HEAVY_DECOMPOSE)
            self.assertLess(time.monotonic() - t0, 5.0 * TIME_SCALE)
            # The server answers the Cancel sent after the timeout (-32005): nothing stays in flight.
            self.assertTrue(wait_until(lambda: quick.in_flight() == 0, 10.0 * TIME_SCALE))
            self.assertEqual(quick.status().scene.name, "default")
        finally:
            quick.close()

    def test_the_server_deadline_answers_timed_out(self) -> None:
        with self.assertRaises(imap.RpcError) as ctx:
            self.client.decompose(**HEAVY_DECOMPOSE, timeout_ms=200)
        self.assertEqual(ctx.exception.code, imap.ErrorCode.TIMED_OUT)

    def test_progress_callbacks_get_the_notifications_of_their_request(self) -> None:
        reports: list = []
        call = self.client.start("decompose", object={"shape": "torus"}, lambda_=0.0005, output="summary",
                                 on_progress=reports.append)
        other = self.client.start("decompose", object={"shape": "torus"}, lambda_=0.0005, output="summary")
        call.result(60)
        other.result(60)
        self.assertGreater(len(reports), 0)
        self.assertTrue(all(isinstance(p, imap.Progress) for p in reports))
        self.assertEqual({p.id for p in reports}, {call.id})
        fractions = [p.fraction for p in reports]
        self.assertEqual(fractions, sorted(fractions))
        self.assertTrue(all(0.0 <= f <= 1.0 for f in fractions))
        self.assertIn(reports[0].state, ("analysing", "repairing", "cutting"))

    def test_a_raising_progress_callback_does_not_stop_the_client(self) -> None:
        def bad(_p: imap.Progress) -> None:
            raise ValueError("callback bug")

        with self.assertWarns(RuntimeWarning):
            r = self.client.decompose(object={"shape": "torus"}, lambda_=0.0005, output="summary", on_progress=bad)
        self.assertGreater(len(r.parts), 1)
        self.assertEqual(self.client.status().scene.name, "default")

    def test_the_client_reconnects_after_the_connection_closed(self) -> None:
        self.assertEqual(self.client.status().scene.name, "default")
        sock = self.client._sock
        sock.shutdown(2)  # the connection breaks under the client
        self.assertTrue(wait_until(lambda: self.client._sock is None, 5.0))
        self.assertEqual(self.client.status().scene.name, "default")


class InterruptTest(unittest.TestCase):
    def test_ctrl_c_in_a_blocking_call_cancels_the_request_on_the_server(self) -> None:
        script = (
            "import sys, imap\n"
            "c = imap.Client(port=int(sys.argv[1]))\n"
            "print('started', flush=True)\n"
            "try:\n"
            "    c.decompose(object={'shape': 'torus', 'params': {'major_segments': 128, 'minor_segments': 64}},\n"
            "                method='acd', lambda_=1e-6, max_parts=4096, output='summary')\n"
            "except KeyboardInterrupt:\n"
            "    print('interrupted', flush=True)\n")
        env = dict(os.environ, PYTHONPATH=str(PACKAGE_DIR), PYTHONDONTWRITEBYTECODE="1")
        with Imapd() as server:
            proc = subprocess.Popen([sys.executable, "-c", script, str(server.port)], stdout=subprocess.PIPE,
                                    text=True, env=env)
            try:
                self.assertEqual(proc.stdout.readline().strip(), "started")
                time.sleep(0.5)
                proc.send_signal(signal.SIGINT)
                out, _ = proc.communicate(timeout=30)
            finally:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
            self.assertEqual(out.strip(), "interrupted")
            # Stopped by the Cancel the client sent, not by the disconnect at its exit.
            self.assertTrue(wait_until(lambda: "method=Decompose" in server.log(), 10.0))
            decompose = [line for line in server.log().splitlines() if "method=Decompose" in line]
            self.assertEqual(len(decompose), 1)
            self.assertIn('message="cancelled (cancelled)"', decompose[0])


class ConnectionTest(unittest.TestCase):
    def test_a_token_is_sent_as_auth(self) -> None:
        with Imapd(["--token", "s3cret"]) as server:
            with imap.Client(port=server.port) as anonymous:
                with self.assertRaises(imap.RpcError) as ctx:
                    anonymous.status()
                self.assertEqual(ctx.exception.name, "unauthorized")
            with imap.Client(port=server.port, token="s3cret") as c:
                self.assertEqual(c.status().scene.name, "default")

    def test_calls_in_flight_fail_with_connection_closed_when_the_server_dies(self) -> None:
        server = Imapd()
        try:
            c = imap.Client(port=server.port)
            call = c.start("decompose", **HEAVY_DECOMPOSE)
            time.sleep(0.2)
            server.kill()
            with self.assertRaises(imap.ConnectionClosed):
                call.result(10)
            c.close()
        finally:
            server.kill()

    def test_connecting_to_a_closed_port_raises_connection_error(self) -> None:
        server = Imapd()
        port = server.port
        server.stop()
        with self.assertRaises(ConnectionError):
            imap.Client(port=port, connect_timeout=2)


class WireEncodingTest(unittest.TestCase):
    def test_dataclasses_encode_as_their_wire_form(self) -> None:
        world = imap.World(robots={"jido": imap.WorldRobot({"base_x": 1.0})},
                           objects={"glass": imap.WorldObject(imap.Pose([1, 2, 0.75]))},
                           attached={"bottle": imap.WorldAttachment("jido"), "mug": None})
        self.assertEqual(imap.types.to_wire({"world": world, "xs": (1, 2)}), {
            "world": {"robots": {"jido": {"configuration": {"base_x": 1.0}}},
                      "objects": {"glass": {"pose": {"position": [1.0, 2.0, 0.75],
                                                     "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}},
                      "attached": {"bottle": {"robot": "jido"}, "mug": None}},
            "xs": [1, 2]})

    def test_a_world_decodes_from_its_wire_form(self) -> None:
        wire = {"robots": {"r": {"configuration": {"q": 1}}},
                "attached": {"o": {"robot": "r", "link": "l", "X_LO": {"position": [0, 0, 1]}}, "p": None}}
        w = imap.types.decode(imap.World, wire)
        self.assertEqual(w.robots["r"].configuration, {"q": 1})
        self.assertEqual(w.attached["o"].X_LO.position, [0, 0, 1])
        self.assertIsNone(w.attached["p"])
        self.assertEqual(w.to_json()["attached"]["o"]["link"], "l")

    def test_the_closest_name_follows_the_servers_rule(self) -> None:
        self.assertEqual(methods.closest("max_grasp", ["max_grasps", "seed"]), "max_grasps")
        self.assertEqual(methods.closest("tilt_step", ["tilt_steps", "tilt_angle"]), "tilt_steps")
        self.assertEqual(methods.closest("sede", ["seed"]), "seed")  # a transposition is one edit
        self.assertIsNone(methods.closest("colour", ["object", "density"]))

    def test_error_names_cover_every_code(self) -> None:
        self.assertEqual(imap.error_name(-32014), "version_conflict")
        self.assertEqual(imap.error_name(-32602), "invalid_params")
        self.assertEqual(imap.error_name(-1), "unknown")


class AsyncClientTest(ImapdSuite, unittest.IsolatedAsyncioTestCase):
    async def test_methods_run_concurrently_on_one_connection(self) -> None:
        async with imap.AsyncClient(port=self.server.port) as c:
            status, grasps, inspected = await asyncio.gather(
                c.status(), c.grasp_plan(object={"shape": "mug"}, max_grasps=2), c.inspect(object=box(1, 1, 2)))
        self.assertIsInstance(status, imap.StatusResult)
        self.assertEqual(status.scene.name, "default")
        self.assertEqual(len(grasps.grasps), 2)
        self.assertAlmostEqual(inspected.volume, 2.0)

    async def test_an_error_reply_raises_rpc_error(self) -> None:
        async with imap.AsyncClient(port=self.server.port) as c:
            with self.assertRaises(imap.RpcError) as ctx:
                await c.plan_path(robot="nobody", goal={"base_x": 1.0})
        self.assertEqual(ctx.exception.name, "not_found")

    async def test_cancelling_the_awaiting_task_stops_the_request_on_the_server(self) -> None:
        async with imap.AsyncClient(port=self.server.port) as c:
            task = asyncio.create_task(c.decompose(**HEAVY_DECOMPOSE))
            await asyncio.sleep(0.3)
            task.cancel()
            with self.assertRaises(asyncio.CancelledError):
                await task
            # Only the Status itself stays in flight once the server stopped the Decompose.
            until = time.monotonic() + 5.0 * TIME_SCALE
            while (await c.status()).requests.in_flight > 1 and time.monotonic() < until:
                await asyncio.sleep(0.05)
            self.assertEqual((await c.status()).requests.in_flight, 1)

    async def test_an_async_call_can_be_cancelled_and_reports_progress(self) -> None:
        reports: list = []
        async with imap.AsyncClient(port=self.server.port) as c:
            call = await c.start("decompose", **HEAVY_DECOMPOSE, on_progress=reports.append)
            await asyncio.sleep(0.4)
            self.assertTrue(await call.cancel())
            with self.assertRaises(imap.RpcError) as ctx:
                await call
        self.assertEqual(ctx.exception.code, imap.ErrorCode.CANCELLED)
        self.assertGreater(len(reports), 0)
        self.assertEqual({p.id for p in reports}, {call.id})

    async def test_an_unknown_keyword_raises_type_error(self) -> None:
        async with imap.AsyncClient(port=self.server.port) as c:
            with self.assertRaises(TypeError) as ctx:
                await c.pick_place(robot="jido", object="glass", place={"support": "x"}, max_grasp=2)
        self.assertIn("did you mean max_grasps?", str(ctx.exception))


if __name__ == "__main__":
    unittest.main()
