"""rclpy side of the introspection verbs: parameter services, node and service graph, service calls.

Turns ROS messages into the plain values of :mod:`avalon_tools.core.ros_text`, which lays
them out as ros2cli does.
"""

from __future__ import annotations

import time
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, ParameterType, ParameterValue
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile

from ..core.echo import MessageFieldError, set_message_fields
from ..core.errors import CliError
from ..core.ros_text import Endpoint, NodeInterfaces, ParamDescription, ParamValue

CLI_NODE_PREFIX = "_avalon"  # the verbs' own nodes, hidden from `node list`


def _wait(executor: Any, future: Any, timeout_s: float, what: str) -> Any:
    executor.spin_until_future_complete(future, timeout_sec=timeout_s)
    if not future.done():
        raise CliError(f"{what}: no answer within {timeout_s:g} s")
    if future.exception() is not None:
        raise CliError(f"{what}: {future.exception()}")
    return future.result()


class ParameterClient:
    """The parameter services of one remote node, called synchronously with timeouts."""

    def __init__(self, node: Node, executor: Any, target: str, timeout_s: float) -> None:
        self.target, self.executor, self.timeout_s = target, executor, timeout_s
        self.client = AsyncParameterClient(node, target)
        deadline = time.monotonic() + timeout_s
        while not self.client.services_are_ready():
            if time.monotonic() > deadline:
                raise CliError(f"node {target} not found (no parameter services within {timeout_s:g} s)")
            executor.spin_once(timeout_sec=0.05)

    def list_names(self) -> list[str]:
        result = _wait(self.executor, self.client.list_parameters(), self.timeout_s, f"{self.target}: list")
        return sorted(result.result.names)

    def get(self, names: list[str]) -> list[tuple[int, ParamValue]]:
        result = _wait(
            self.executor, self.client.get_parameters(names), self.timeout_s, f"{self.target}: get"
        )
        if len(result.values) != len(names):  # the node's service failed on one of them
            raise CliError(f"{self.target} answered {len(result.values)} of {len(names)} values")
        return [(v.type, parameter_value_to_python(v)) for v in result.values]

    def describe(self, names: list[str]) -> list[ParamDescription]:
        future = self.client.describe_parameters(names)
        result = _wait(self.executor, future, self.timeout_s, f"{self.target}: describe")
        return [description(d) for d in result.descriptors]

    def set(self, values: dict[str, ParamValue]) -> list[tuple[str, bool, str]]:
        """Set each parameter (one request per name, as ros2cli does); (name, successful, reason)."""
        params = [Parameter(name, value=value) for name, value in values.items()]
        future = self.client.set_parameters(params)
        result = _wait(self.executor, future, self.timeout_s, f"{self.target}: set")
        return [(p.name, r.successful, r.reason) for p, r in zip(params, result.results, strict=True)]


def description(d: ParameterDescriptor) -> ParamDescription:
    """rcl_interfaces ParameterDescriptor -> plain :class:`ParamDescription`."""
    fr = d.floating_point_range[0] if d.floating_point_range else None
    ir = d.integer_range[0] if d.integer_range else None
    return ParamDescription(
        name=d.name,
        type_id=d.type,
        description=d.description,
        read_only=d.read_only,
        additional_constraints=d.additional_constraints,
        float_range=(fr.from_value, fr.to_value, fr.step) if fr else None,
        integer_range=(ir.from_value, ir.to_value, ir.step) if ir else None,
    )


def value_type(value: ParameterValue) -> int:
    return int(value.type) if value is not None else ParameterType.PARAMETER_NOT_SET


def node_names(
    node: Node, executor: Any, settle_s: float = 0.5, max_s: float = 4.0, min_s: float = 1.0
) -> list[str]:
    """Fully qualified names of the graph's nodes once discovery settled for ``settle_s`` after at
    least ``min_s`` (at most ``max_s``); the verbs' own nodes are hidden."""
    start = last_change = time.monotonic()
    seen: list[str] = []
    while (
        time.monotonic() - last_change < settle_s or time.monotonic() - start < min_s
    ) and time.monotonic() - start < max_s:
        executor.spin_once(timeout_sec=0.05)
        now = sorted(
            (ns.rstrip("/") + "/" + n)
            for n, ns in node.get_node_names_and_namespaces()
            if not n.startswith(CLI_NODE_PREFIX)
        )
        if now != seen:
            seen, last_change = now, time.monotonic()
    return seen


def split_name(full: str) -> tuple[str, str]:
    """'/ns/name' -> ('name', '/ns')."""
    ns, _, name = full.rpartition("/")
    return name, ns or "/"


def node_interfaces(node: Node, full_name: str) -> NodeInterfaces:
    """Topics and services of one node, as ``ros2 node info`` lists them (actions apart)."""
    name, ns = split_name(full_name)
    services = dict(node.get_service_names_and_types_by_node(name, ns))
    clients = dict(node.get_client_names_and_types_by_node(name, ns))
    info = NodeInterfaces(
        subscribers=_hide_action_topics(dict(node.get_subscriber_names_and_types_by_node(name, ns))),
        publishers=_hide_action_topics(dict(node.get_publisher_names_and_types_by_node(name, ns))),
        service_servers={k: v for k, v in services.items() if "/_action/" not in k},
        service_clients={k: v for k, v in clients.items() if "/_action/" not in k},
        action_servers=_actions(services),
        action_clients=_actions(clients),
    )
    return info


def _hide_action_topics(entries: dict[str, list[str]]) -> dict[str, list[str]]:
    return {k: v for k, v in entries.items() if "/_action/" not in k}


def _actions(services: dict[str, list[str]]) -> dict[str, list[str]]:
    out = {}
    for srv, types in services.items():
        if srv.endswith("/_action/send_goal"):
            out[srv[: -len("/_action/send_goal")]] = [t.replace("_SendGoal", "") for t in types]
    return out


def endpoints(node: Node, topic: str, publishers: bool) -> list[Endpoint]:
    """Publishers (or subscriptions) of ``topic`` with their QoS, for ``topic info -v``."""
    infos = (
        node.get_publishers_info_by_topic(topic)
        if publishers
        else node.get_subscriptions_info_by_topic(topic)
    )
    return [_endpoint(i) for i in infos]


def _endpoint(info: Any) -> Endpoint:
    qos: QoSProfile = info.qos_profile
    type_hash = getattr(info, "topic_type_hash", "")
    return Endpoint(
        node_name=info.node_name,
        node_namespace=info.node_namespace,
        topic_type=info.topic_type,
        endpoint_type=info.endpoint_type.name,
        gid=".".join(f"{b:02x}" for b in info.endpoint_gid),
        reliability=qos.reliability.name,
        history=qos.history.name,
        depth=int(qos.depth),
        durability=qos.durability.name,
        lifespan=_duration_text(qos.lifespan.nanoseconds),
        deadline=_duration_text(qos.deadline.nanoseconds),
        liveliness=qos.liveliness.name,
        liveliness_lease_duration=_duration_text(qos.liveliness_lease_duration.nanoseconds),
        type_hash=str(type_hash) if type_hash else "",
    )


def _duration_text(ns: int) -> str:
    # rmw reports "infinite" as the largest duration it has
    return "Infinite" if ns <= 0 or ns >= 0x7FFFFFFF * 10**9 else f"{ns} nanoseconds"


def service_class(type_name: str) -> type:
    """The Python class of 'pkg/srv/Name'; CliError when it is not installed."""
    import importlib

    parts = type_name.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "srv", parts[1]]
    if len(parts) != 3 or parts[1] != "srv":
        raise CliError(f"'{type_name}' is not a service type (expected pkg/srv/Name)")
    try:
        module = importlib.import_module(f"{parts[0]}.srv")
    except ImportError:
        raise CliError(f"unknown service package '{parts[0]}' (is it built and sourced?)") from None
    cls = getattr(module, parts[2], None)
    if cls is None or not hasattr(cls, "Request"):
        raise CliError(f"package '{parts[0]}' has no service type '{parts[2]}'")
    return cls


def call_service(
    node: Node, executor: Any, service: str, srv_type: type, values: dict, timeout_s: float
) -> tuple[Any, Any]:
    """Call ``service`` once with a request filled from ``values``; (request, response)."""
    request = srv_type.Request()
    try:
        set_message_fields(request, values)
    except MessageFieldError as exc:
        raise CliError(str(exc)) from None
    client = node.create_client(srv_type, service)
    try:
        if not client.wait_for_service(timeout_sec=timeout_s):
            raise CliError(f"service {service} is not available (waited {timeout_s:g} s)")
        response = _wait(executor, client.call_async(request), timeout_s, f"service {service}")
    finally:
        node.destroy_client(client)
    return request, response
