"""Benchmarks of the user tools against live nodes.

``tools.foxglove_fanout_msgs_per_s``: one Foxglove WebSocket client on every channel while the
launcher's sim profile runs, against a direct subscriber of the same topics in the same window.


``tools.param_set_ms_p99``: from a set request (rcl_interfaces SetParameters, as `avalon
param set` and `ros2 param set` send it) until the node's output shows the new value. The
node is the servo driver on a pseudo-tty with an emulated Maestro (the drivers' own
:class:`~avalon_drivers.core.maestro.MaestroEmulator`) and no command, so it holds the
safe position; each set changes ``sail_eased_rad`` and the time runs until an
``actuators/state`` with that sail target arrives. It includes the node's loop period
(``rate_hz`` 100 here: up to 10 ms). The peer in the same run is a plain get round trip of
the same parameter (``tools.param_get_ms_p99``); their ratio is ``tools.param_set_get_ratio``.
"""

from __future__ import annotations

import asyncio
import json
import os
import re
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from functools import cache
from pathlib import Path

from bench import ROOT
from bench.registry import benchmark

SUBPROTOCOL = "foxglove.sdk.v1"  # the pinned foxglove-sdk's name of foxglove.websocket.v1
MESSAGE_DATA = 0x01  # server binary opcode
HIDDEN = ("/rosout", "/parameter_events")  # not bridged (foxglove_bridge.HIDDEN_TOPICS)


class GraphCounter:
    """A plain rclpy subscriber of every given topic (QoS matched to the publishers with a deep
    history, so a busy executor falls behind instead of dropping; raw bytes, nothing
    deserialized), stamping each arrival per topic: the graph's message rate as DDS delivers
    it to a direct subscriber, the baseline of what the bridge should forward."""

    def __init__(self, topics: dict[str, str]) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from avalon_tools.nodes.rosio import matched_qos, message_class

        self._ctx = rclpy.Context()
        rclpy.init(context=self._ctx)
        self.node = rclpy.create_node("_avalon_fanout_counter", context=self._ctx)
        self.arrivals: dict[str, list[tuple[float, bytes]]] = {t: [] for t in topics}
        for topic, msgtype in topics.items():
            self.node.create_subscription(
                message_class(msgtype),
                topic,
                lambda raw, got=self.arrivals[topic]: got.append((time.monotonic(), raw)),
                matched_qos(self.node, topic, depth=1000),
                raw=True,
            )
        self._ex = SingleThreadedExecutor(context=self._ctx)
        self._ex.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self._ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        import rclpy

        self._stop.set()
        self._thread.join(5.0)
        self._ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._ctx)


def _key(cdr: bytes) -> bytes:
    """A message's identity: its CDR bytes without the trailing alignment padding, which
    differs between a network and an intra-process delivery (seen: the bridge's own
    heartbeats reach it with 3 padding bytes fewer than a subscriber elsewhere gets)."""
    return bytes(cdr).rstrip(b"\x00")


async def _fanout(
    url: str, warmup_s: float, window_s: float
) -> tuple[dict[str, int], dict[str, int], dict[str, int]]:
    """Connect, wait until the advertised channels stop growing, subscribe to every one with
    a GraphCounter beside, and count both over the same window, per topic: messages delivered
    to the client, received by the direct subscriber, and lost (received directly in the
    window, their CDR bytes never delivered to the client)."""
    import websockets

    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        channels: dict[str, dict] = {}
        quiet_since = time.monotonic()
        while time.monotonic() - quiet_since < 3.0:  # topics are advertised as they appear
            try:
                msg = await asyncio.wait_for(ws.recv(), 0.5)
            except TimeoutError:
                continue
            if isinstance(msg, str) and json.loads(msg).get("op") == "advertise":
                channels.update({c["topic"]: c for c in json.loads(msg)["channels"]})
                quiet_since = time.monotonic()
        topics = {t: c["schemaName"] for t, c in channels.items() if t not in HIDDEN}
        counter = GraphCounter(topics)
        try:
            subs = [{"id": i + 1, "channelId": channels[t]["id"]} for i, t in enumerate(sorted(topics))]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            by_id = {i + 1: t for i, t in enumerate(sorted(topics))}
            arrivals: dict[str, list[float]] = {t: [] for t in topics}
            payloads: dict[str, set[bytes]] = {t: set() for t in topics}
            t0 = time.monotonic() + warmup_s
            t1 = t0 + window_s
            while time.monotonic() < t1 + 0.5:  # a little after the window for the latency
                try:
                    msg = await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    continue
                if isinstance(msg, bytes) and msg[0] == MESSAGE_DATA:
                    (sub_id,) = struct.unpack_from("<I", msg, 1)
                    arrivals[by_id[sub_id]].append(time.monotonic())
                    payloads[by_id[sub_id]].add(_key(msg[13:]))  # after opcode, id, log time
            direct = {t: [raw for x, raw in v if t0 <= x < t1] for t, v in counter.arrivals.items()}
        finally:
            counter.close()
        delivered = {t: sum(t0 <= x < t1 for x in v) for t, v in arrivals.items()}
        graph = {t: len(v) for t, v in direct.items()}
        lost = {t: sum(_key(raw) not in payloads[t] for raw in v) for t, v in direct.items()}
        return delivered, graph, lost


@benchmark("tools.foxglove_fanout_msgs_per_s", unit="msgs/s", goal=">= the graph's rate (ratio >= 1.0)")
def foxglove_fanout_msgs_per_s(warmup_s: float = 3.0, window_s: float = 15.0) -> float:
    """Messages per second `avalon foxglove` delivers to one WebSocket client subscribed to
    every channel while the sim profile runs (lockstep, accelerated); beside it, in the same
    process and window, a direct rclpy subscriber of the same topics gives the graph's rate.
    Prints both, their ratio (delivered / graph; window edges and the bridge's latency move
    it by a message or two per topic) and the messages lost (received directly, never
    delivered to the client: the exact no-loss check)."""
    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    avalon = str(ROOT / "scripts" / "avalon")
    with tempfile.TemporaryDirectory() as tmp:
        launch = subprocess.Popen(
            [avalon, "launch", "sim", "--run-dir", str(Path(tmp) / "run")],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log = Path(tmp) / "bridge.log"
        bridge = subprocess.Popen(
            [avalon, "foxglove", "--port", "0"],
            stdout=open(log, "wb"),
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            url = ""
            deadline = time.monotonic() + 60.0
            while not url and time.monotonic() < deadline:
                m = re.search(r"listening on (ws://\S+)", log.read_text(errors="replace"))
                url = m.group(1) if m else ""
                time.sleep(0.2)
            if not url:
                return float("nan")
            time.sleep(5.0)  # the sim profile up and running
            per_topic, per_topic_graph, lost = asyncio.run(_fanout(url, warmup_s, window_s))
        finally:
            for p in (bridge, launch):
                os.killpg(p.pid, signal.SIGINT)
            for p in (bridge, launch):
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
    delivered = sum(per_topic.values()) / window_s
    graph = sum(per_topic_graph.values()) / window_s
    ratio = delivered / graph if graph else float("nan")
    print(
        f"foxglove fan-out: {len(per_topic)} channels, delivered {delivered:.1f} msgs/s, graph (direct "
        f"subscriber) {graph:.1f} msgs/s, ratio {ratio:.3f}, lost {sum(lost.values())} of "
        f"{sum(per_topic_graph.values())}; per topic delivered/graph/lost: "
        + ", ".join(f"{t} {per_topic[t]}/{per_topic_graph[t]}/{lost[t]}" for t in sorted(per_topic)),
        file=sys.stderr,
    )
    return delivered


SETS = 300
RATE_HZ = 100.0


def _maestro(fd: int) -> None:
    """Answer the servo driver's commands on the pty's far end until the pty closes."""
    from avalon_drivers.core.maestro import MaestroEmulator

    emu = MaestroEmulator()
    while True:
        try:
            data = os.read(fd, 4096)
        except OSError:
            return
        reply = emu.feed(data)
        if reply:
            os.write(fd, reply)


@cache
def _run(n: int = SETS) -> tuple[list[float], list[float]]:
    """(set -> output ms, get round trip ms), n of each."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from avalon_common.ros.qos import SENSOR
    from avalon_msgs.msg import ActuatorState

    os.environ.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    master, slave = os.openpty()
    threading.Thread(target=_maestro, args=(master,), daemon=True).start()
    with tempfile.TemporaryDirectory() as tmp:
        log = open(Path(tmp) / "servo.log", "wb")  # noqa: SIM115 - closed below
        proc = subprocess.Popen(
            [
                str(ROOT / "scripts" / "avalon"),
                "run",
                "avalon_drivers",
                "servo_driver",
                "--ros-args",
                "-r",
                "__ns:=/param_bench",
                "-p",
                f"port:={os.ttyname(slave)}",
                "-p",
                f"rate_hz:={RATE_HZ}",
                "-p",
                "read_timeout_s:=0.005",
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        ctx = rclpy.Context()
        rclpy.init(context=ctx)
        node = rclpy.create_node("param_set_bench", context=ctx)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        seen: list[tuple[float, float]] = []  # (arrival monotonic s, |sail target| rad)
        node.create_subscription(
            ActuatorState,
            "/param_bench/actuators/state",
            lambda m: seen.append((time.monotonic(), abs(m.sail_target))),
            SENSOR,
        )
        client = AsyncParameterClient(node, "/param_bench/servo_driver")
        try:
            deadline = time.monotonic() + 60.0
            while not (client.services_are_ready() and seen):
                if time.monotonic() > deadline or proc.poll() is not None:
                    raise RuntimeError(f"servo driver not up (see {log.name})")
                ex.spin_once(timeout_sec=0.05)
            set_ms, get_ms = [], []
            for k in range(n):
                target = 0.9 if k % 2 == 0 else 1.0
                t0 = time.monotonic()
                future = client.set_parameters([Parameter("sail_eased_rad", value=target)])
                while not any(t >= t0 and abs(v - target) < 0.005 for t, v in seen[-5:]):
                    if time.monotonic() - t0 > 5.0:
                        raise RuntimeError(f"sail target {target} never showed")
                    ex.spin_once(timeout_sec=0.01)
                set_ms.append((time.monotonic() - t0) * 1e3)
                ex.spin_until_future_complete(future, timeout_sec=5.0)
                if not future.result().results[0].successful:
                    raise RuntimeError(f"set refused: {future.result().results[0].reason}")
                t0 = time.monotonic()
                got = client.get_parameters(["sail_eased_rad"])
                ex.spin_until_future_complete(got, timeout_sec=5.0)
                if not got.done():
                    raise RuntimeError("get: no answer")
                get_ms.append((time.monotonic() - t0) * 1e3)
            return set_ms, get_ms
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
            log.close()
            os.close(master)
            os.close(slave)


def _p99(ms: list[float]) -> float:
    import numpy as np

    return float(np.percentile(ms, 99))


@benchmark("tools.param_set_ms_p99", unit="ms", goal="<= 50 (ros2cli users expect well under 100)")
def param_set_ms_p99() -> float:
    """Set through the parameter service until the node's output shows it, p99 of 300 sets."""
    return _p99(_run()[0])


@benchmark("tools.param_get_ms_p99", unit="ms", goal="(peer: a get round trip, same run)")
def param_get_ms_p99() -> float:
    """A get round trip of the same parameter, p99 of 300."""
    return _p99(_run()[1])


@benchmark("tools.param_set_get_ratio", unit="ratio", goal="(set -> behaviour / get, p99)")
def param_set_get_ratio() -> float:
    """tools.param_set_ms_p99 / tools.param_get_ms_p99 of the same run."""
    set_ms, get_ms = _run()
    return _p99(set_ms) / _p99(get_ms)
