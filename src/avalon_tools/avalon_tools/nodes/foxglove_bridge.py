"""foxglove_bridge: the live graph in Foxglove, over the Foxglove WebSocket protocol.

Serves ``foxglove.websocket.v1`` with the pinned ``foxglove-sdk`` on ``host:port``
(127.0.0.1:8765 by default, Foxglove's default connection). Every topic that has a publisher
is advertised as it appears, with its ``ros2msg`` schema (the definition text bags carry,
from :class:`avalon_common.core.typestore.TypeRegistry`) and ``cdr`` encoding; messages go
out as the DDS bytes, never deserialized, and only while a client subscribes. Parameters of
every node are readable and settable from Foxglove's Parameters panel, named
``/node.parameter`` as the ROS 2 foxglove_bridge names them.
"""

from __future__ import annotations

import argparse
import sys
import threading
from collections.abc import Sequence
from typing import Any

import foxglove
from rclpy.utilities import remove_ros_args

from avalon_common.core.typestore import TypeDefinitionError, TypeRegistry
from avalon_common.ros.node import AvalonNode, spin_node

from ..core.errors import CliError
from ..core.ros_text import ParamValue, coerce_to_type
from .graphio import CLI_NODE_PREFIX, ParameterClient, node_names
from .rosio import cli_node, matched_qos, message_class

HIDDEN_TOPICS = ("/rosout", "/parameter_events")


def split_parameter_name(name: str) -> tuple[str, str]:
    """'/sailor.heading_pid.kp' -> ('/sailor', 'heading_pid.kp'); node names hold no '.'."""
    node, sep, param = name.partition(".")
    if not sep or not node.startswith("/") or not param:
        raise CliError(f"parameter name {name!r} is not '/node.parameter'")
    return node, param


def to_foxglove(name: str, value: ParamValue) -> foxglove.Parameter:
    """A ROS parameter value as a Foxglove parameter (doubles keep their type on the wire)."""
    if isinstance(value, float):
        return foxglove.Parameter(name, value=value, type=foxglove.ParameterType.Float64)
    if isinstance(value, list) and value and all(isinstance(v, float) for v in value):
        return foxglove.Parameter(name, value=value, type=foxglove.ParameterType.Float64Array)
    return foxglove.Parameter(name, value=value)


class ParameterBridge:
    """Parameter services of the graph's nodes, called from the WebSocket server's thread.

    A node and executor of their own (own rclpy context) so the calls never spin the bridge
    node's executor from another thread; one call at a time.
    """

    def __init__(self, timeout_s: float = 3.0) -> None:
        self.timeout_s = timeout_s
        self._lock = threading.Lock()
        self._cm = cli_node(f"{CLI_NODE_PREFIX}_foxglove_params")
        self.node, self.executor = self._cm.__enter__()
        self._clients: dict[str, ParameterClient] = {}

    def close(self) -> None:
        self._cm.__exit__(None, None, None)

    def _client(self, target: str) -> ParameterClient:
        if target not in self._clients:
            self._clients[target] = ParameterClient(self.node, self.executor, target, self.timeout_s)
        return self._clients[target]

    def get(self, names: Sequence[str]) -> list[foxglove.Parameter]:
        """Values of '/node.param' names; all parameters of all nodes when ``names`` is empty."""
        with self._lock:
            wanted: dict[str, list[str]] = {}
            if names:
                for full in names:
                    node, param = split_parameter_name(full)
                    wanted.setdefault(node, []).append(param)
            else:
                for node in node_names(self.node, self.executor, min_s=0.0):
                    try:
                        wanted[node] = self._client(node).list_names()
                    except CliError:
                        continue  # a node without parameter services
            out = []
            for node, params in wanted.items():
                try:
                    values = self._client(node).get(params)
                except CliError:
                    continue
                out += [to_foxglove(f"{node}.{p}", v) for p, (t, v) in zip(params, values, strict=True) if t]
            return out

    def set(self, parameters: Sequence[foxglove.Parameter]) -> list[foxglove.Parameter]:
        """Set each parameter on its node (ints coerced for double parameters); the values after."""
        with self._lock:
            by_node: dict[str, dict[str, ParamValue]] = {}
            for p in parameters:
                node, param = split_parameter_name(p.name)
                by_node.setdefault(node, {})[param] = p.get_value()
            for node, values in by_node.items():
                client = self._client(node)
                types = {d.name: d.type_id for d in client.describe(list(values))}
                client.set({n: coerce_to_type(v, types.get(n, 0)) for n, v in values.items()})
        return self.get([p.name for p in parameters])


class Listener(foxglove.ServerListener):
    """Parameter requests of Foxglove clients, answered through :class:`ParameterBridge`."""

    def __init__(self, params: ParameterBridge, log: Any) -> None:
        self.params, self.log = params, log

    def on_get_parameters(
        self, client: Any, param_names: list[str], request_id: str | None = None
    ) -> list[foxglove.Parameter]:
        try:
            return self.params.get(param_names)
        except CliError as exc:
            self.log.warning(f"get parameters: {exc}")
            return []

    def on_set_parameters(
        self, client: Any, parameters: list[foxglove.Parameter], request_id: str | None = None
    ) -> list[foxglove.Parameter]:
        try:
            return self.params.set(parameters)
        except CliError as exc:
            self.log.warning(f"set parameters: {exc}")
            return []


class FoxgloveBridge(AvalonNode):
    """Advertises every published topic to Foxglove clients and forwards its CDR bytes."""

    def __init__(self, cli: argparse.Namespace | None = None) -> None:
        super().__init__("foxglove_bridge")
        # it forwards every topic whoever publishes it: many publishers are normal here
        self.diagnostics.check_inputs = False
        host = self.declare("host", "127.0.0.1", "address the WebSocket server listens on", read_only=True)
        port = self.declare("port", 8765, "WebSocket port (0 = any free port)", (0, 65535), read_only=True)
        period = self.declare(
            "discovery_period_s", 0.5, "how often new topics are looked for", (0.05, 10.0), read_only=True
        )
        if cli is not None:  # command-line flags of `avalon foxglove` win
            host, port = cli.host or host, cli.port if cli.port is not None else port
        self.registry = TypeRegistry()
        self.channels: dict[str, foxglove.Channel] = {}
        self.forwarded = 0  # messages handed to the server for subscribed clients
        self._skipped: set[str] = set()
        self.params = ParameterBridge()
        try:
            self.server = foxglove.start_server(
                name="avalon",
                host=host,
                port=port,
                capabilities=[foxglove.Capability.Parameters],
                server_listener=Listener(self.params, self.get_logger()),
                supported_encodings=["cdr"],
            )
        except RuntimeError as exc:  # e.g. the port is taken: a user's mistake, one line
            self.params.close()
            raise ValueError(f"cannot serve Foxglove on {host}:{port}: {exc}") from None
        self.port = self.server.port
        self.get_logger().info(
            f"Foxglove WebSocket server on ws://{host}:{self.port} (foxglove.websocket.v1)"
        )
        print(f"foxglove: listening on ws://{host}:{self.port}", flush=True)
        self.create_timer(period, self.discover)
        self.discover()

    def discover(self) -> None:
        """Advertise and subscribe every topic that has a publisher and no channel yet."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.channels or topic in self._skipped or topic in HIDDEN_TOPICS:
                continue
            infos = [
                i
                for i in self.get_publishers_info_by_topic(topic)
                if not i.node_name.startswith(CLI_NODE_PREFIX)
            ]
            if infos:
                self._bridge(topic, types[0], infos)

    def _bridge(self, topic: str, msgtype: str, infos: Sequence[Any]) -> None:
        expected = str(infos[0].topic_type_hash)
        try:
            cls = message_class(msgtype)
            typedef = self.registry.definition(
                msgtype, expected if expected.startswith("RIHS01_") else None, cls=cls
            )
        except (TypeDefinitionError, CliError) as exc:
            self._skipped.add(topic)
            self.get_logger().warning(f"not bridging {topic}: {exc}")
            return
        schema = foxglove.Schema(name=typedef.msgtype, encoding="ros2msg", data=typedef.msgdef.encode())
        channel = foxglove.Channel(topic, message_encoding="cdr", schema=schema)
        self.channels[topic] = channel
        clock = self.get_clock()

        def forward(data: bytes, channel: foxglove.Channel = channel) -> None:
            if channel.has_sinks():  # no client subscribed: nothing to send
                channel.log(data, log_time=clock.now().nanoseconds)
                self.forwarded += 1

        self.create_subscription(cls, topic, forward, matched_qos(self, topic), raw=True)

    def destroy_node(self) -> None:
        self.server.stop()
        self.params.close()
        super().destroy_node()


def add_foxglove_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--host", default=None, help="listen address (default 127.0.0.1; 0.0.0.0 for the LAN)")
    p.add_argument("--port", type=int, default=None, help="WebSocket port (default 8765; 0 = any free)")


def run_bridge(args: argparse.Namespace, ros_args: Sequence[str] | None = None) -> int:
    """Run the bridge until Ctrl-C (used by `avalon foxglove` and the console script)."""
    return spin_node(lambda: FoxgloveBridge(args), ["foxglove_bridge", *(ros_args or [])])


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``foxglove_bridge``."""
    argv = list(sys.argv if argv is None else argv)
    cli = remove_ros_args(argv)[1:]
    ros_args = argv[argv.index("--ros-args") :] if "--ros-args" in argv else None
    parser = argparse.ArgumentParser(prog="foxglove_bridge", description="serve the graph to Foxglove")
    add_foxglove_arguments(parser)
    return run_bridge(parser.parse_args(cli), ros_args)


if __name__ == "__main__":
    raise SystemExit(main())
