"""`avalon foxglove`: the live graph over the Foxglove WebSocket protocol, read by a real client.

The pinned foxglove-sdk speaks the protocol under its current subprotocol name,
``foxglove.sdk.v1`` (the same messages as ``foxglove.websocket.v1``, renamed; the SDK
refuses the old name with HTTP 400, as the ROS 2 foxglove_bridge 3.x does).
"""

from __future__ import annotations

import asyncio
import json
import re
import struct
import subprocess
import sys

import pytest
import websockets
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from avalon_tools.nodes.foxglove_bridge import split_parameter_name, to_foxglove
from rosutil import Processes, start_short_sim_graph, wait_until

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01  # server binary opcode


def test_parameter_names_and_values() -> None:
    assert split_parameter_name("/sailor.heading_pid.kp") == ("/sailor", "heading_pid.kp")
    assert split_parameter_name("/ns/sailor.gc_after_tick") == ("/ns/sailor", "gc_after_tick")
    from avalon_tools.core.errors import CliError

    with pytest.raises(CliError, match="is not '/node.parameter'"):
        split_parameter_name("sailor")
    assert to_foxglove("/a.x", 1.0).get_value() == 1.0 and isinstance(
        to_foxglove("/a.x", 1.0).get_value(), float
    )
    assert to_foxglove("/a.n", 3).get_value() == 3


@pytest.fixture(scope="module")
def bridge(tmp_path_factory: pytest.TempPathFactory):
    """sailor + simulator (short scenario, real time) + the bridge on a free port; yields the URL."""
    logs = tmp_path_factory.mktemp("foxglove")
    procs = Processes()
    try:
        start_short_sim_graph(procs, logs)
        procs.start(
            [sys.executable, "-m", "avalon_tools.cli", "foxglove", "--port", "0"], log=logs / "bridge.log"
        )
        url: list[str] = []

        def listening() -> bool:
            m = re.search(r"listening on (ws://\S+)", (logs / "bridge.log").read_text(errors="replace"))
            url[:] = [m.group(1)] if m else []
            return bool(m)

        assert wait_until(listening, timeout_s=60.0), (logs / "bridge.log").read_text()
        yield url[0]
    finally:
        procs.close()


async def _advertised(ws, wanted: set[str], timeout_s: float) -> dict[str, dict]:
    """Channels by topic once every ``wanted`` topic is advertised (topics are advertised as they appear)."""
    channels: dict[str, dict] = {}
    while not wanted <= set(channels):
        msg = await asyncio.wait_for(ws.recv(), timeout_s)
        if isinstance(msg, str):
            op = json.loads(msg)
            if op["op"] == "advertise":
                channels.update({c["topic"]: c for c in op["channels"]})
    return channels


async def _messages(ws, ids: dict[int, str], n_each: int, timeout_s: float) -> dict[str, list[bytes]]:
    got: dict[str, list[bytes]] = {t: [] for t in ids.values()}
    while any(len(v) < n_each for v in got.values()):
        msg = await asyncio.wait_for(ws.recv(), timeout_s)
        if isinstance(msg, bytes) and msg[0] == MESSAGE_DATA:
            sub_id, _log_time = struct.unpack_from("<IQ", msg, 1)
            got[ids[sub_id]].append(msg[13:])
    return got


def test_topics_advertised_with_ros2msg_schemas_and_cdr_decoded_by_rosbags(bridge: str) -> None:
    topics = {"/imu/data", "/wind/apparent", "/sim/truth", "/gps/fix", "/control/actuators"}

    async def session() -> tuple[dict[str, dict], dict[str, list[bytes]], dict]:
        async with websockets.connect(bridge, subprotocols=[SUBPROTOCOL]) as ws:
            info = json.loads(await ws.recv())
            channels = await _advertised(ws, topics, 30.0)
            ids = {i + 1: t for i, t in enumerate(sorted(topics))}
            subs = [{"id": i, "channelId": channels[t]["id"]} for i, t in ids.items()]
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            return channels, await _messages(ws, ids, 3, 30.0), info

    channels, data, info = asyncio.run(session())
    assert (
        info["op"] == "serverInfo"
        and "parameters" in info["capabilities"]
        and info["supportedEncodings"] == ["cdr"]
    )
    assert "/rosout" not in channels and "/parameter_events" not in channels
    imu = channels["/imu/data"]
    assert (imu["encoding"], imu["schemaEncoding"], imu["schemaName"]) == (
        "cdr",
        "ros2msg",
        "sensor_msgs/msg/Imu",
    )
    # The schema Foxglove gets is enough to decode the bytes: build a typestore from it alone.
    for topic in topics:
        ch = channels[topic]
        store = get_typestore(Stores.EMPTY)
        store.register(_types_from_schema(ch["schemaName"], ch["schema"]))
        for raw in data[topic]:
            store.deserialize_cdr(raw, ch["schemaName"])
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    for raw in data["/imu/data"]:
        q = jazzy.deserialize_cdr(raw, "sensor_msgs/msg/Imu").orientation
        assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-6
    store = get_typestore(Stores.EMPTY)
    store.register(_types_from_schema("avalon_msgs/msg/Wind", channels["/wind/apparent"]["schema"]))
    winds = [store.deserialize_cdr(raw, "avalon_msgs/msg/Wind") for raw in data["/wind/apparent"]]
    assert all(0.0 < w.speed < 30.0 for w in winds)


def _types_from_schema(name: str, schema: str) -> dict:
    """A ros2msg schema (main definition, then '====' separated 'MSG: pkg/Type' dependencies)."""
    parts = re.split(r"^=+\n", schema, flags=re.M)
    types = dict(get_types_from_msg(parts[0], name))
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        dep = header.removeprefix("MSG: ").strip()
        dep = dep if "/msg/" in dep else dep.replace("/", "/msg/", 1)
        types.update(get_types_from_msg(body, dep))
    return types


def test_a_parameter_set_through_foxglove_reaches_the_node(bridge: str) -> None:
    async def session(value: float) -> list[dict]:
        async with websockets.connect(bridge, subprotocols=[SUBPROTOCOL]) as ws:
            await ws.send(
                json.dumps(
                    {
                        "op": "setParameters",
                        "parameters": [{"name": "/sailor.heading_pid.kp", "value": value}],
                        "id": "s",
                    }
                )
            )
            while True:
                msg = await asyncio.wait_for(ws.recv(), 30.0)
                if isinstance(msg, str) and json.loads(msg).get("id") == "s":
                    return json.loads(msg)["parameters"]

    def sailor_kp() -> str:
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "avalon_tools.cli",
                "param",
                "get",
                "/sailor",
                "heading_pid.kp",
                "--hide-type",
            ],
            capture_output=True,
            text=True,
            timeout=30,
        )
        return out.stdout.strip()

    assert wait_until(lambda: sailor_kp() != "", timeout_s=30.0)
    answer = asyncio.run(session(0.9))
    assert answer == [{"name": "/sailor.heading_pid.kp", "type": "float64", "value": 0.9}]
    assert sailor_kp() == "0.9"
    # out of the parameter's range (0..10): refused by the node, the old value stays
    answer = asyncio.run(session(50.0))
    assert answer[0]["value"] == 0.9 and sailor_kp() == "0.9"


def test_the_bridge_is_a_node_with_read_only_server_parameters(bridge: str) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "avalon_tools.cli", "param", "describe", "/foxglove_bridge", "port"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert "    Read only: true" in out.stdout.splitlines(), out.stdout + out.stderr
