"""Launch profiles: YAML -> validated NodeSpecs (pure; no rclpy).

```yaml
domain_id: 42                 # optional; else ROS_DOMAIN_ID from the environment
network: subnet               # optional: DDS discovery of the nodes, localhost | subnet
                              # (ROS_AUTOMATIC_DISCOVERY_RANGE); unset = the environment's,
                              # LOCALHOST when that says nothing
env: {KEY: value}             # for every node
use_sim_time: true            # default for every node
restart: {max_restarts: 5, backoff_initial_s: 0.5, backoff_max_s: 8.0, stable_after_s: 30.0}
shutdown: {sigint_timeout_s: 5.0, sigterm_timeout_s: 3.0}
nodes:
  - name: sailor              # unique; becomes the node name (__node:=)
    package: avalon_control
    executable: sailor
    namespace: ""             # optional
    params_file: sailor.yaml  # optional, str or list; relative to the profile's folder
    parameters: {gain: 1.0}   # optional inline parameters
    remap: {imu/data: imu/raw}
    env: {}
    args: []                  # extra argv before --ros-args
    respawn: true             # restart when it dies
```
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .resolve import ResolveError, package_prefix, resolve_executable

TOP_KEYS = {
    "domain_id",
    "network",
    "env",
    "use_sim_time",
    "restart",
    "shutdown",
    "nodes",
    "description",
    "record",
}
NODE_KEYS = {
    "name",
    "package",
    "executable",
    "namespace",
    "params_file",
    "parameters",
    "remap",
    "env",
    "args",
    "respawn",
    "use_sim_time",
}
RESTART_KEYS = {"max_restarts", "backoff_initial_s", "backoff_max_s", "stable_after_s"}
SHUTDOWN_KEYS = {"sigint_timeout_s", "sigterm_timeout_s"}
#: profile ``network`` -> ROS_AUTOMATIC_DISCOVERY_RANGE: ``subnet`` for a boat seen from shore
DISCOVERY_RANGES = {"localhost": "LOCALHOST", "subnet": "SUBNET"}


def discovery_range(network: str, where: str = "network") -> str:
    """ROS_AUTOMATIC_DISCOVERY_RANGE for a profile's ``network`` (localhost | subnet);
    ProfileError naming ``where`` for anything else."""
    if network not in DISCOVERY_RANGES:
        raise ProfileError(f"{where}: expected one of {', '.join(DISCOVERY_RANGES)}, got {network!r}")
    return DISCOVERY_RANGES[network]


class ProfileError(ValueError):
    """A bad launch profile; the message names the file, node and key."""


@dataclass(frozen=True)
class RestartPolicy:
    """Back-off restarts: the first restart after a crash is immediate; each further one in a
    row waits ``backoff_initial_s``, doubling up to ``backoff_max_s``.

    A node that crashed once is usually fine again at once, and the boat is without it until
    then (a dead IMU node is a boat without heading); the back-off is for crash loops.
    After ``max_restarts`` restarts without ``stable_after_s`` of uptime in between, give up.
    """

    max_restarts: int = 5
    backoff_initial_s: float = 0.5
    backoff_max_s: float = 8.0
    stable_after_s: float = 30.0

    def delay(self, consecutive_failures: int) -> float:
        """Seconds to wait before restart number ``consecutive_failures`` (1-based)."""
        if consecutive_failures <= 1:
            return 0.0
        return min(self.backoff_max_s, self.backoff_initial_s * 2 ** (consecutive_failures - 2))


@dataclass(frozen=True)
class ShutdownPolicy:
    """SIGINT, wait, SIGTERM, wait, SIGKILL."""

    sigint_timeout_s: float = 5.0
    sigterm_timeout_s: float = 3.0


@dataclass(frozen=True)
class NodeSpec:
    """One node process of a profile."""

    name: str
    package: str
    executable: str
    executable_path: Path
    namespace: str = ""
    params_files: tuple[Path, ...] = ()
    parameters: dict[str, Any] = field(default_factory=dict)
    remap: dict[str, str] = field(default_factory=dict)
    env: dict[str, str] = field(default_factory=dict)
    args: tuple[str, ...] = ()
    respawn: bool = True
    use_sim_time: bool | None = None

    def argv(self, inline_params_file: Path | None = None) -> list[str]:
        """Command line, ros2-run style: exe [args] --ros-args -r __node:=... --params-file ..."""
        argv = [str(self.executable_path), *self.args, "--ros-args", "-r", f"__node:={self.name}"]
        if self.namespace:
            argv += [
                "-r",
                f"__ns:={self.namespace if self.namespace.startswith('/') else '/' + self.namespace}",
            ]
        for f in self.params_files:
            argv += ["--params-file", str(f)]
        if inline_params_file is not None:
            argv += ["--params-file", str(inline_params_file)]
        for src, dst in self.remap.items():
            argv += ["-r", f"{src}:={dst}"]
        return argv

    def inline_parameters(self) -> dict[str, Any]:
        """Inline parameters plus use_sim_time, as a ROS 2 params-file mapping."""
        params = dict(self.parameters)
        if self.use_sim_time is not None:
            params["use_sim_time"] = self.use_sim_time
        return {"/**": {"ros__parameters": params}} if params else {}


@dataclass(frozen=True)
class Profile:
    """A validated launch profile."""

    path: Path
    nodes: tuple[NodeSpec, ...]
    domain_id: int | None = None
    network: str | None = None  # localhost | subnet; None = the environment's discovery range
    env: dict[str, str] = field(default_factory=dict)
    restart: RestartPolicy = RestartPolicy()
    shutdown: ShutdownPolicy = ShutdownPolicy()
    description: str = ""

    def node(self, name: str) -> NodeSpec:
        for n in self.nodes:
            if n.name == name:
                return n
        raise KeyError(name)


def _check_keys(where: str, data: dict, allowed: set[str]) -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ProfileError(f"{where}: unknown key '{unknown[0]}' (allowed: {', '.join(sorted(allowed))})")


def _mapping(where: str, value: Any) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ProfileError(f"{where}: expected a mapping, got {type(value).__name__}")
    return value


def _num(where: str, value: Any, kind: type = float, minimum: float = 0.0) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value < minimum:
        raise ProfileError(f"{where}: expected a number >= {minimum}, got {value!r}")
    return kind(value)


def load_profile(path: str | os.PathLike[str]) -> Profile:
    """Read and validate a profile; raise ProfileError with one line naming the problem."""
    path = Path(path)
    if not path.is_file():
        raise ProfileError(f"profile '{path}' not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ProfileError(f"{path}: bad YAML{where}: {getattr(exc, 'problem', exc)}") from None
    return parse_profile(data, path)


def parse_profile(data: Any, path: Path) -> Profile:
    """Validate an already-parsed profile mapping (``path`` for messages and relative files)."""
    if not isinstance(data, dict):
        raise ProfileError(f"{path}: a profile is a mapping with a 'nodes' list")
    _check_keys(str(path), data, TOP_KEYS)
    base = path.parent
    env = {str(k): str(v) for k, v in _mapping(f"{path}: env", data.get("env")).items()}
    restart_raw = _mapping(f"{path}: restart", data.get("restart"))
    _check_keys(f"{path}: restart", restart_raw, RESTART_KEYS)
    restart = RestartPolicy(
        **{
            k: _num(f"{path}: restart.{k}", v, int if k == "max_restarts" else float)
            for k, v in restart_raw.items()
        }
    )
    shut_raw = _mapping(f"{path}: shutdown", data.get("shutdown"))
    _check_keys(f"{path}: shutdown", shut_raw, SHUTDOWN_KEYS)
    shutdown = ShutdownPolicy(**{k: _num(f"{path}: shutdown.{k}", v) for k, v in shut_raw.items()})
    domain = data.get("domain_id")
    if domain is not None:
        domain = _num(f"{path}: domain_id", domain, int)
        if domain > 232:
            raise ProfileError(f"{path}: domain_id {domain} is outside 0..232")
    network = data.get("network")
    if network is not None:
        discovery_range(str(network), f"{path}: network")
        network = str(network)
    default_sim_time = data.get("use_sim_time")
    nodes_raw = data.get("nodes")
    if not isinstance(nodes_raw, list) or not nodes_raw:
        raise ProfileError(f"{path}: 'nodes' must be a non-empty list")
    nodes: list[NodeSpec] = []
    seen: set[str] = set()
    for i, raw in enumerate(nodes_raw):
        where = f"{path}: nodes[{i}]"
        if not isinstance(raw, dict):
            raise ProfileError(f"{where}: expected a mapping")
        _check_keys(where, raw, NODE_KEYS)
        for key in ("name", "package", "executable"):
            if not isinstance(raw.get(key), str) or not raw[key]:
                raise ProfileError(f"{where}: missing '{key}'")
        name = raw["name"]
        where = f"{path}: node '{name}'"
        if name in seen:
            raise ProfileError(f"{path}: duplicate node name '{name}'")
        seen.add(name)
        try:
            exe = resolve_executable(raw["package"], raw["executable"])
        except ResolveError as exc:
            raise ProfileError(f"{where}: {exc}") from None
        pf = raw.get("params_file") or []
        pf_list = [pf] if isinstance(pf, str) else pf
        if not isinstance(pf_list, list):
            raise ProfileError(f"{where}: params_file must be a path or a list of paths")
        params_files = []
        for f in pf_list:
            p = Path(os.path.expandvars(str(f)))
            p = p if p.is_absolute() else base / p
            if not p.is_file():
                raise ProfileError(f"{where}: params file '{p}' not found")
            params_files.append(p)
        args = raw.get("args") or []
        if not isinstance(args, list):
            raise ProfileError(f"{where}: args must be a list")
        sim_time = raw.get("use_sim_time", default_sim_time)
        nodes.append(
            NodeSpec(
                name=name,
                package=raw["package"],
                executable=raw["executable"],
                executable_path=exe,
                namespace=str(raw.get("namespace") or ""),
                params_files=tuple(params_files),
                parameters=dict(_mapping(f"{where}: parameters", raw.get("parameters"))),
                remap={str(k): str(v) for k, v in _mapping(f"{where}: remap", raw.get("remap")).items()},
                env={str(k): str(v) for k, v in _mapping(f"{where}: env", raw.get("env")).items()},
                args=tuple(os.path.expandvars(str(a)) for a in args),
                respawn=bool(raw.get("respawn", True)),
                use_sim_time=None if sim_time is None else bool(sim_time),
            )
        )
    return Profile(
        path=path,
        nodes=tuple(nodes),
        domain_id=domain,
        network=network,
        env=env,
        restart=restart,
        shutdown=shutdown,
        description=str(data.get("description", "")),
    )


# --- operations on profiles ------------------------------------------------------------------


def profile_path(name_or_path: str) -> Path:
    """A path, or the name of a bundled profile (sim, hil, boat, replay)."""
    p = Path(name_or_path)
    if p.exists() or p.suffix in (".yaml", ".yml"):
        return p
    try:
        bundled = (
            package_prefix("avalon_tools") / "share" / "avalon_tools" / "profiles" / f"{name_or_path}.yaml"
        )
    except ResolveError:
        return p
    return bundled


def default_run_dir(profile: Path) -> Path:
    """``runs/<local time>-<profile name>`` in the workspace (``AVALON_ROOT``, else the current folder)."""
    root = Path(os.environ.get("AVALON_ROOT", "."))
    return root / "runs" / f"{time.strftime('%Y%m%d-%H%M%S')}-{profile.stem}"


def with_recorder(profile: Profile, output: Path) -> Profile:
    """``profile`` plus a recorder node that records every topic (-a) into bag ``output``.

    The recorder comes first, so it is up before the nodes whose topics it records. When
    the profile runs on sim time, messages are stamped with /clock time (like ``ros2 bag
    record --use-sim-time``), so bag time, header stamps and a replayed /clock agree;
    otherwise with system time. It is not respawned: a restarted recorder would need a new
    bag directory. ProfileError when ``output`` exists, the profile has a node named
    'recorder' already, or the recorder is not installed.
    """
    output = Path(output).resolve()
    if output.exists():
        raise ProfileError(f"record output '{output}' exists already, not overwriting")
    if any(n.name == "recorder" for n in profile.nodes):
        raise ProfileError(f"{profile.path}: the profile already has a node named 'recorder'")
    try:
        exe = resolve_executable("avalon_tools", "recorder")
    except ResolveError as exc:
        raise ProfileError(f"cannot record: {exc}") from None
    sim_time = any(n.use_sim_time for n in profile.nodes)
    node = NodeSpec(
        name="recorder",
        package="avalon_tools",
        executable="recorder",
        executable_path=exe,
        args=("-a", "-o", str(output), *(("--use-sim-time",) if sim_time else ())),
        respawn=False,
        use_sim_time=sim_time,
    )
    return dataclasses.replace(profile, nodes=(node, *profile.nodes))
