"""Launcher acceptance: restarts after kill -9, clean SIGINT shutdown, restart service, bad profiles."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from avalon_common.ros.qos import COMMAND
from avalon_msgs.msg import Heartbeat
from avalon_msgs.srv import RestartNode
from rosutil import ROOT, ros_node, spin_until, wait_until

AVALON = str(ROOT / "scripts" / "avalon")


def write_profile(tmp_path: Path, nodes: list[dict], **top) -> Path:
    path = tmp_path / "profile.yaml"
    path.write_text(yaml.safe_dump({"nodes": nodes, **top}))
    return path


def descendants(pid: int) -> set[int]:
    """All live processes whose parent chain reaches ``pid`` (via /proc)."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
                parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
    out, frontier = set(), {pid}
    while frontier:
        nxt = {c for c, p in parents.items() if p in frontier} - out
        out |= nxt
        frontier = nxt
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.fixture
def launcher(tmp_path):
    procs = []

    def start(profile: Path, *extra: str) -> subprocess.Popen:
        p = subprocess.Popen(
            [AVALON, "launch", str(profile), "--run-dir", str(tmp_path / "run"), *extra],
            stdout=open(tmp_path / "launcher.out", "wb"),
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        procs.append(p)
        return p

    yield start
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)


class Beats:
    """Heartbeats per node name with arrival times."""

    def __init__(self):
        self.by_node: dict[str, list[tuple[float, int, int]]] = {}

    def __call__(self, msg: Heartbeat) -> None:
        self.by_node.setdefault(msg.node_name, []).append((time.monotonic(), msg.sequence, msg.pid))

    def pid(self, name: str) -> int | None:
        return self.by_node[name][-1][2] if self.by_node.get(name) else None


def test_kill9_restarts_within_3s_and_other_node_keeps_beating(launcher, tmp_path):
    profile = write_profile(
        tmp_path,
        [
            {"name": "alpha", "package": "avalon_common", "executable": "dummy_node"},
            {"name": "beta", "package": "avalon_common", "executable": "dummy_node"},
        ],
        restart={"backoff_initial_s": 0.2},
    )
    proc = launcher(profile)
    beats = Beats()
    with ros_node("hb_watch") as (node, ex):
        node.create_subscription(Heartbeat, "heartbeat", beats, COMMAND)
        assert spin_until(ex, lambda: beats.pid("/alpha") and beats.pid("/beta"), 20.0), "nodes never beat"
        old_pid = beats.pid("/alpha")
        t_kill = time.monotonic()
        os.kill(old_pid, signal.SIGKILL)
        back = spin_until(ex, lambda: beats.pid("/alpha") not in (None, old_pid), 10.0)
        t_back = time.monotonic()
        assert back, "alpha never came back"
        # back within 3 s (measured ~1 s: immediate first restart, start-up,
        # and a heartbeat as soon as our subscription matches)
        assert t_back - t_kill <= 3.0, f"alpha back after {t_back - t_kill:.2f} s"
        print(f"alpha back after {t_back - t_kill:.2f} s")
        spin_until(ex, lambda: False, 1.0)
        times = [t for t, _, _ in beats.by_node["/beta"] if t >= t_kill - 1.0]
        gaps = [b - a for a, b in zip(times, times[1:], strict=False)]
        assert max(gaps) < 1.25, f"beta stopped heartbeating for {max(gaps):.2f} s"
    assert proc.poll() is None
    log = (tmp_path / "run" / "launcher.log").read_text()
    assert "alpha died" in log and "restart 1/" in log
    assert (tmp_path / "run" / "alpha.log").read_text().count("dummy started") == 2


def test_sigint_stops_every_child_within_5s(launcher, tmp_path):
    profile = write_profile(
        tmp_path,
        [
            {"name": "a", "package": "avalon_common", "executable": "dummy_node"},
            {"name": "b", "package": "avalon_common", "executable": "dummy_node"},
        ],
    )
    proc = launcher(profile)
    assert wait_until(
        lambda: (
            (tmp_path / "run" / "b.log").exists()
            and "dummy started" in (tmp_path / "run" / "b.log").read_text()
        ),
        20.0,
    )
    children = descendants(proc.pid)
    assert len([c for c in children if alive(c)]) >= 2
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    proc.wait(10)
    assert all(wait_until(lambda c=c: not alive(c), 5.0 - (time.monotonic() - t0)) for c in children), (
        "a child outlived the launcher"
    )
    assert time.monotonic() - t0 <= 5.0
    assert proc.returncode == 0


def test_restart_service_and_give_up_after_max_restarts(launcher, tmp_path):
    profile = write_profile(
        tmp_path,
        [
            {"name": "steady", "package": "avalon_common", "executable": "dummy_node"},
            {
                "name": "crashy",
                "package": "avalon_common",
                "executable": "dummy_node",
                "parameters": {"exit_after_s": 0.2},
            },
        ],
        restart={"max_restarts": 2, "backoff_initial_s": 0.1},
    )
    launcher(profile)
    log = tmp_path / "run" / "launcher.log"
    assert wait_until(lambda: log.exists() and "giving up" in log.read_text(), 30.0)
    text = log.read_text()
    assert "ERROR: crashy died 3 times in a row" in text
    with ros_node("restart_client") as (node, ex):
        cli = node.create_client(RestartNode, "launcher/restart_node")
        assert spin_until(ex, cli.service_is_ready, 10.0)
        fut = cli.call_async(RestartNode.Request(node_name="steady", reason="test"))
        assert spin_until(ex, fut.done, 10.0)
        assert fut.result().success and fut.result().restarts == 1
        fut = cli.call_async(RestartNode.Request(node_name="nobody"))
        assert spin_until(ex, fut.done, 10.0)
        assert not fut.result().success and "unknown node 'nobody'" in fut.result().message
    assert wait_until(lambda: (tmp_path / "run" / "steady.log").read_text().count("dummy started") == 2, 10.0)


@pytest.mark.parametrize(
    "content, expected",
    [
        ("nodes: [{name: a, package: nopkg, executable: x}]", "package 'nopkg' not found"),
        ("nodes: [{name: a, package: avalon_common, executable: nope}]", "no executable 'nope'"),
        (
            "nodes: [{name: a, package: avalon_common, executable: dummy_node, params_file: missing.yaml}]",
            "params file",
        ),
        (
            "nodes: [{name: a, package: avalon_common, executable: dummy_node, colour: red}]",
            "unknown key 'colour'",
        ),
        ("nodes: [{name: a, package: avalon_common, executable: dummy_node}\n  bad: [", "bad YAML"),
        (
            "network: wifi\nnodes: [{name: a, package: avalon_common, executable: dummy_node}]",
            "network: expected one of localhost, subnet, got 'wifi'",
        ),
        (
            "nodes: [{name: a, package: avalon_common, executable: dummy_node},"
            " {name: a, package: avalon_common, executable: dummy_node}]",
            "duplicate node name 'a'",
        ),
    ],
)
def test_bad_profile_one_line_error(tmp_path, content, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    res = subprocess.run(
        [AVALON, "launch", str(path), "--run-dir", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], res.stderr
    assert "Traceback" not in res.stderr + res.stdout


def test_avalon_run_matches_installed_script(tmp_path):
    exe = ROOT / "install" / "avalon_common" / "lib" / "avalon_common" / "dummy_node"
    outs = []
    for argv in ([AVALON, "run", "avalon_common", "dummy_node"], [str(exe)]):
        p = subprocess.Popen(
            [*argv, "--ros-args", "-p", "x:=1", "-p", "label:=hi"],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        line = ""
        try:
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                line = p.stdout.readline()
                if line.startswith("params:") or not line:
                    break
        finally:
            os.killpg(p.pid, signal.SIGINT)
            p.wait(10)
        outs.append(line.strip())
    assert outs[0] == outs[1] == "params: x=1.0 label=hi"


def test_profile_operations_recorder_first_and_refusals(tmp_path):
    from avalon_tools.core.profile import ProfileError, load_profile, profile_path, with_recorder

    assert (
        profile_path("sim")
        == ROOT / "install" / "avalon_tools" / "share" / "avalon_tools" / "profiles" / "sim.yaml"
    )
    assert profile_path(str(tmp_path / "mine.yaml")) == tmp_path / "mine.yaml"  # a path stays a path
    sim = load_profile(profile_path("sim"))
    rec = with_recorder(sim, tmp_path / "bag")
    assert [n.name for n in rec.nodes] == ["recorder", *(n.name for n in sim.nodes)]
    assert rec.nodes[0].args == ("-a", "-o", str(tmp_path / "bag"), "--use-sim-time")
    assert rec.nodes[0].use_sim_time and not rec.nodes[0].respawn
    with pytest.raises(ProfileError, match="already has a node named 'recorder'"):
        with_recorder(rec, tmp_path / "bag2")
    (tmp_path / "taken").mkdir()
    with pytest.raises(ProfileError, match="exists already"):
        with_recorder(sim, tmp_path / "taken")


def test_launcher_script_parses_its_own_arguments(tmp_path):
    exe = ROOT / "install" / "avalon_tools" / "lib" / "avalon_tools" / "launcher"
    path = write_profile(tmp_path, [{"name": "a", "package": "nopkg", "executable": "x"}])
    res = subprocess.run([str(exe), str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        f"launcher: error: {path}: node 'a': package 'nopkg' not found (is the workspace built and sourced?)"
    ]
    res = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "--record DIR" in res.stdout


def test_network_option_sets_the_discovery_range_of_the_nodes(tmp_path):
    import dataclasses

    from avalon_tools.core.profile import load_profile
    from avalon_tools.core.supervisor import Supervisor

    nodes = [{"name": "a", "package": "avalon_common", "executable": "dummy_node"}]
    plain = load_profile(write_profile(tmp_path, nodes))
    assert plain.network is None
    env = Supervisor(plain, tmp_path / "run1", base_env={}).env
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"  # the default stays on this host
    subnet = load_profile(write_profile(tmp_path, nodes, network="subnet"))
    assert subnet.network == "subnet"
    env = Supervisor(subnet, tmp_path / "run2", base_env={"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}).env
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    # `avalon launch --network localhost` overrides a profile's subnet
    local = dataclasses.replace(subnet, network="localhost")
    assert (
        Supervisor(local, tmp_path / "run3", base_env={}).env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    )
