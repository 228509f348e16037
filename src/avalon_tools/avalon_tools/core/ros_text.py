"""Text of the introspection verbs, laid out as ros2cli prints it (`ros2 param|node|service|topic`).

Pure Python on plain values: the ROS side (`avalon_tools.nodes.graphio`) turns messages into
these values, so the layouts are tested without a graph.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import yaml

from .errors import CliError

#: rcl_interfaces/msg/ParameterType numbers -> the names ros2cli prints.
PARAMETER_TYPE_NAMES = {
    0: "not set",
    1: "boolean",
    2: "integer",
    3: "double",
    4: "string",
    5: "byte array",
    6: "boolean array",
    7: "integer array",
    8: "double array",
    9: "string array",
}
#: ``ros2 param get``'s label for each type.
_VALUE_LABELS = {
    1: "Boolean value is:",
    2: "Integer value is:",
    3: "Double value is:",
    4: "String value is:",
    5: "Byte values are:",
    6: "Boolean values are:",
    7: "Integer values are:",
    8: "Double values are:",
    9: "String values are:",
}

ParamValue = bool | int | float | str | list[bool] | list[int] | list[float] | list[str] | bytes | None


@dataclass(frozen=True)
class ParamDescription:
    """A parameter's descriptor as plain values (rcl_interfaces/msg/ParameterDescriptor)."""

    name: str
    type_id: int
    description: str = ""
    read_only: bool = False
    additional_constraints: str = ""
    float_range: tuple[float, float, float] | None = None  # (from, to, step)
    integer_range: tuple[int, int, int] | None = None


@dataclass(frozen=True)
class Endpoint:
    """One publisher or subscription of a topic (``ros2 topic info -v``)."""

    node_name: str
    node_namespace: str
    topic_type: str
    endpoint_type: str  # "PUBLISHER" | "SUBSCRIPTION"
    gid: str
    reliability: str
    history: str
    depth: int
    durability: str
    lifespan: str = "Infinite"
    deadline: str = "Infinite"
    liveliness: str = "AUTOMATIC"
    liveliness_lease_duration: str = "Infinite"
    type_hash: str = ""


@dataclass
class NodeInterfaces:
    """What ``ros2 node info`` lists: names -> types per kind."""

    subscribers: dict[str, list[str]] = field(default_factory=dict)
    publishers: dict[str, list[str]] = field(default_factory=dict)
    service_servers: dict[str, list[str]] = field(default_factory=dict)
    service_clients: dict[str, list[str]] = field(default_factory=dict)
    action_servers: dict[str, list[str]] = field(default_factory=dict)
    action_clients: dict[str, list[str]] = field(default_factory=dict)


def node_name(name: str) -> str:
    """'sailor' or '/sailor' -> '/sailor' (the fully qualified name the graph reports)."""
    name = name.strip()
    if not name or name == "/":
        raise CliError("empty node name")
    return name if name.startswith("/") else "/" + name


def parse_value(text: str) -> ParamValue:
    """A value typed on the command line, read as YAML like ros2cli does ('1' int, '1.0' double)."""
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError as exc:
        raise CliError(f"cannot read {text!r} as a value: {str(exc).splitlines()[0]}") from None
    return check_value(value, text)


def check_value(value: object, shown: str) -> ParamValue:
    """``value`` if it can be a ROS parameter (scalar or homogeneous list), else CliError."""
    if value is None or isinstance(value, bool | int | float | str | bytes):
        return value
    if isinstance(value, list):
        kinds = {type(v) for v in value}
        if kinds <= {int, float} and float in kinds:
            return [float(v) for v in value]
        if len(kinds) <= 1 and kinds <= {bool, int, float, str}:
            return value
        raise CliError(f"{shown!r}: a parameter array holds values of one type")
    raise CliError(f"{shown!r} is not a parameter value (scalar or list)")


def coerce_to_type(value: ParamValue, type_id: int) -> ParamValue:
    """An integer given for a double parameter becomes a double (``1`` for ``kp``); else unchanged."""
    if type_id == 3 and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if type_id == 8 and isinstance(value, list) and all(isinstance(v, int) for v in value):
        return [float(v) for v in value]
    return value


def format_value(value: ParamValue) -> str:
    """A value as ``ros2 param get`` prints it (Python reprs for lists, as ros2cli does)."""
    if isinstance(value, float) and math.isfinite(value):
        return repr(value)
    return str(value)


def format_get(type_id: int, value: ParamValue, hide_type: bool = False) -> str:
    """``ros2 param get`` output: 'Double value is: 0.8', or just the value with --hide-type."""
    if type_id == 0:
        return "Parameter not set."
    text = format_value(value)
    return text if hide_type else f"{_VALUE_LABELS[type_id]} {text}"


def format_list(names_by_node: Mapping[str, Sequence[str]], show_header: bool) -> str:
    """``ros2 param list``: '/node:' headers (when several nodes) and two-space indented names."""
    lines: list[str] = []
    for node, names in sorted(names_by_node.items()):
        if show_header:
            lines.append(f"{node}:")
        lines.extend(f"  {n}" for n in sorted(names))
    return "\n".join(lines)


def format_describe(d: ParamDescription) -> str:
    """``ros2 param describe`` block for one parameter."""
    lines = [f"Parameter name: {d.name}", f"  Type: {PARAMETER_TYPE_NAMES.get(d.type_id, str(d.type_id))}"]
    if d.description:
        lines.append(f"  Description: {d.description}")
    if d.read_only or d.additional_constraints or d.float_range or d.integer_range:
        lines.append("  Constraints:")
        if d.read_only:
            lines.append("    Read only: true")
        if d.additional_constraints:
            lines.append(f"    Additional constraints: {d.additional_constraints}")
        for rng in (d.float_range, d.integer_range):
            if rng is not None:
                lines.append(f"    Min value: {rng[0]}")
                lines.append(f"    Max value: {rng[1]}")
                if rng[2]:
                    lines.append(f"    Step: {rng[2]}")
    return "\n".join(lines)


def dump_yaml(values_by_node: Mapping[str, Mapping[str, ParamValue]]) -> str:
    """``ros2 param dump``: '/node: {ros__parameters: {...}}' YAML, loadable by --params-file."""
    doc = {node: {"ros__parameters": dict(sorted(values.items()))} for node, values in values_by_node.items()}
    return yaml.safe_dump(doc, default_flow_style=False, sort_keys=False)


def parameters_for_node(doc: object, node: str, source: str) -> dict[str, ParamValue]:
    """The ``ros__parameters`` of a params file that apply to ``node`` ('/**' first, then its own key).

    Nested mappings flatten to dotted names (``heading_pid: {kp: 1}`` -> ``heading_pid.kp``).
    """
    if not isinstance(doc, dict):
        raise CliError(f"{source}: not a parameters file (expected '/node: {{ros__parameters: ...}}')")
    wanted = [k for k in ("/**", node, node.lstrip("/")) if k in doc]
    if not wanted:
        raise CliError(f"{source}: no section for {node} or /** (sections: {', '.join(map(str, doc))})")
    out: dict[str, ParamValue] = {}
    for key in wanted:
        section = doc[key]
        if not isinstance(section, dict) or "ros__parameters" not in section:
            raise CliError(f"{source}: section {key!r} has no 'ros__parameters'")
        out.update(_flatten(section["ros__parameters"], "", source))
    return out


def _flatten(tree: object, prefix: str, source: str) -> dict[str, ParamValue]:
    if not isinstance(tree, dict):
        raise CliError(f"{source}: 'ros__parameters' must be a mapping")
    out: dict[str, ParamValue] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + ".", source))
        else:
            out[name] = check_value(value, name)
    return out


def format_node_info(name: str, info: NodeInterfaces) -> str:
    """``ros2 node info`` layout."""
    lines = [name]
    sections = (
        ("Subscribers", info.subscribers),
        ("Publishers", info.publishers),
        ("Service Servers", info.service_servers),
        ("Service Clients", info.service_clients),
        ("Action Servers", info.action_servers),
        ("Action Clients", info.action_clients),
    )
    for title, entries in sections:
        lines.append(f"  {title}:")
        lines.extend(f"    {n}: {', '.join(t)}" for n, t in sorted(entries.items()))
    return "\n".join(lines)


def format_names_and_types(entries: Iterable[tuple[str, Sequence[str]]], show_types: bool) -> str:
    """``ros2 service list [-t]`` / ``topic list -t``: 'name [type]' lines."""
    lines = []
    for n, types in sorted(entries):
        lines.append(f"{n} [{', '.join(types)}]" if show_types else n)
    return "\n".join(lines)


def format_endpoint(e: Endpoint) -> str:
    """One endpoint block of ``ros2 topic info -v``."""
    lines = [
        f"Node name: {e.node_name}",
        f"Node namespace: {e.node_namespace}",
        f"Topic type: {e.topic_type}",
    ]
    if e.type_hash:
        lines.append(f"Topic type hash: {e.type_hash}")
    lines += [
        f"Endpoint type: {e.endpoint_type}",
        f"GID: {e.gid}",
        "QoS profile:",
        f"  Reliability: {e.reliability}",
        f"  History (Depth): {e.history} ({e.depth})",
        f"  Durability: {e.durability}",
        f"  Lifespan: {e.lifespan}",
        f"  Deadline: {e.deadline}",
        f"  Liveliness: {e.liveliness}",
        f"  Liveliness lease duration: {e.liveliness_lease_duration}",
    ]
    return "\n".join(lines)


def format_topic_info(
    topic_type: str, publishers: Sequence[Endpoint], subscriptions: Sequence[Endpoint], verbose: bool
) -> str:
    """``ros2 topic info [-v]`` output."""
    if not verbose:
        return "\n".join(
            [
                f"Type: {topic_type}",
                f"Publisher count: {len(publishers)}",
                f"Subscription count: {len(subscriptions)}",
            ]
        )
    lines = [f"Type: {topic_type}", "", f"Publisher count: {len(publishers)}", ""]
    for e in publishers:
        lines += [format_endpoint(e), ""]
    lines += [f"Subscription count: {len(subscriptions)}", ""]
    for e in subscriptions:
        lines += [format_endpoint(e), ""]
    return "\n".join(lines).rstrip("\n")
