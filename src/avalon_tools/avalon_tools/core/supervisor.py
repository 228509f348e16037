"""Process supervisor of the launcher: one OS process per node, restarts with back-off.

Pure Python (subprocess + threads), no rclpy: the launcher node wraps it and serves
`launcher/restart_node`. Every child runs in its own process group (so we can signal it and
anything it spawned) and dies with the launcher even on SIGKILL (PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import yaml

from .profile import NodeSpec, Profile, discovery_range

_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> Callable[[], None]:
    def preexec() -> None:
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except OSError:
            pass
        if os.getppid() != parent_pid:  # the launcher died before prctl took effect
            os._exit(1)

    return preexec


def _is_stopped(pid: int) -> bool:
    """True when the process is stopped (state T/t in /proc/PID/stat), e.g. by SIGSTOP."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2 :][:1] in ("T", "t")


@dataclass
class ManagedNode:
    """Run-time state of one node process."""

    spec: NodeSpec
    proc: subprocess.Popen | None = None
    state: str = "new"  # new | running | backoff | stopping | stopped | failed
    restarts: int = 0
    consecutive_failures: int = 0
    started_at: float = 0.0
    next_start_at: float = 0.0
    pids: list[int] = field(default_factory=list)
    pump: threading.Thread | None = None


class Supervisor:
    """Starts, watches, restarts and stops the nodes of a profile."""

    def __init__(
        self,
        profile: Profile,
        run_dir: Path,
        console: IO[str] | None = None,
        base_env: dict[str, str] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.profile = profile
        self.run_dir = run_dir
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.console = console if console is not None else sys.stdout
        self.clock = clock
        self._lock = threading.RLock()
        self._out_lock = threading.Lock()
        self.nodes = {spec.name: ManagedNode(spec) for spec in profile.nodes}
        env = dict(os.environ if base_env is None else base_env)
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        if profile.network is not None:
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery_range(profile.network)
        if profile.domain_id is not None:
            env["ROS_DOMAIN_ID"] = str(profile.domain_id)
        env.update(profile.env)
        env["PYTHONUNBUFFERED"] = "1"
        env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
        self.env = env
        self._log = open(run_dir / "launcher.log", "a", buffering=1)

    # --- output -------------------------------------------------------------------------
    def say(self, text: str) -> None:
        """A launcher message: console and launcher.log."""
        line = f"[launcher] {text}"
        with self._out_lock:
            print(line, file=self.console, flush=True)
            self._log.write(line + "\n")

    def _pump(self, name: str, stream: IO[bytes]) -> None:
        with open(self.run_dir / f"{name}.log", "ab", buffering=0) as log:
            for raw in iter(stream.readline, b""):
                log.write(raw)
                text = raw.decode(errors="replace").rstrip("\n")
                with self._out_lock:
                    print(f"[{name}] {text}", file=self.console, flush=True)
        stream.close()

    # --- lifecycle ----------------------------------------------------------------------
    def _inline_params(self, spec: NodeSpec) -> Path | None:
        params = spec.inline_parameters()
        if not params:
            return None
        path = self.run_dir / "params" / f"{spec.name}.yaml"
        path.parent.mkdir(exist_ok=True)
        path.write_text(yaml.safe_dump(params))
        return path

    def _spawn(self, node: ManagedNode) -> None:
        spec = node.spec
        argv = spec.argv(self._inline_params(spec))
        env = {**self.env, **spec.env}
        proc = subprocess.Popen(
            argv,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
            preexec_fn=_die_with_parent(os.getpid()),
        )
        node.proc = proc
        node.pids.append(proc.pid)
        node.state = "running"
        node.started_at = self.clock()
        node.pump = threading.Thread(target=self._pump, args=(spec.name, proc.stdout), daemon=True)
        node.pump.start()
        self.say(f"started {spec.name} (pid {proc.pid}): {' '.join(argv)}")

    def start_all(self) -> None:
        """Start every node in profile order."""
        with self._lock:
            for node in self.nodes.values():
                self._spawn(node)

    def poll(self) -> None:
        """Reap exited nodes, schedule restarts with back-off, start those that are due."""
        now = self.clock()
        with self._lock:
            for node in self.nodes.values():
                if node.state == "running" and node.proc is not None and node.proc.poll() is not None:
                    code = node.proc.returncode
                    uptime = now - node.started_at
                    if uptime >= self.profile.restart.stable_after_s:
                        node.consecutive_failures = 0
                    if not node.spec.respawn:
                        node.state = "stopped"
                        self.say(f"{node.spec.name} exited with code {code}; respawn is off")
                        continue
                    node.consecutive_failures += 1
                    if node.consecutive_failures > self.profile.restart.max_restarts:
                        node.state = "failed"
                        self.say(
                            f"ERROR: {node.spec.name} died {node.consecutive_failures} times in a row "
                            f"(last exit code {code}); giving up (max_restarts="
                            f"{self.profile.restart.max_restarts})"
                        )
                        continue
                    delay = self.profile.restart.delay(node.consecutive_failures)
                    node.state = "backoff"
                    node.next_start_at = now + delay
                    self.say(
                        f"{node.spec.name} died (exit code {code}) after {uptime:.1f} s; "
                        f"restart {node.consecutive_failures}/{self.profile.restart.max_restarts} "
                        f"in {delay:.1f} s"
                    )
                elif node.state == "backoff" and now >= node.next_start_at:
                    node.restarts += 1
                    self._spawn(node)

    def restart(self, name: str, reason: str = "") -> tuple[bool, str, int]:
        """Restart ``name`` now (stop it if running). Returns (success, message, restarts)."""
        with self._lock:
            node = self.nodes.get(name)
            if node is None:
                return False, f"unknown node '{name}' (known: {', '.join(self.nodes)})", 0
            if node.proc is not None and node.proc.poll() is None:
                if _is_stopped(node.proc.pid):
                    # a hung (SIGSTOPped) process cannot act on SIGINT/SIGTERM: waiting for
                    # it would only add the shutdown timeouts to the outage
                    self._signal(node, signal.SIGKILL)
                    node.proc.wait(2.0)
                    self._signal(node, signal.SIGKILL)
                else:
                    self._stop_one(node)
            node.restarts += 1
            node.consecutive_failures = 0
            self.say(f"restarting {name} on request" + (f": {reason}" if reason else ""))
            self._spawn(node)
            return True, f"restarted {name} (pid {node.proc.pid if node.proc else '?'})", node.restarts

    def _signal(self, node: ManagedNode, sig: int) -> None:
        if node.proc is None:
            return
        try:
            os.killpg(node.proc.pid, sig)
        except ProcessLookupError:
            pass

    def _stop_one(self, node: ManagedNode) -> None:
        pol = self.profile.shutdown
        node.state = "stopping"
        for sig, timeout in (
            (signal.SIGINT, pol.sigint_timeout_s),
            (signal.SIGTERM, pol.sigterm_timeout_s),
            (signal.SIGKILL, 2.0),
        ):
            if node.proc is None or node.proc.poll() is not None:
                break
            self._signal(node, sig)
            try:
                node.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.say(f"{node.spec.name} ignored {signal.Signals(sig).name} for {timeout:.1f} s")
        # the group may hold children of the node even after the leader is gone
        self._signal(node, signal.SIGKILL)
        node.state = "stopped"

    def stop_all(self) -> None:
        """Stop every node in reverse order: SIGINT, then SIGTERM, then SIGKILL after timeouts."""
        with self._lock:
            running = [
                n for n in reversed(list(self.nodes.values())) if n.proc is not None and n.proc.poll() is None
            ]
            for node in running:
                self._signal(node, signal.SIGINT)
            pol = self.profile.shutdown
            deadline = self.clock() + pol.sigint_timeout_s
            for node in running:
                try:
                    node.proc.wait(max(0.0, deadline - self.clock()))  # type: ignore[union-attr]
                except subprocess.TimeoutExpired:
                    pass
            for node in running:
                self._stop_one(node)  # SIGTERM/SIGKILL for the ones still there
            for node in self.nodes.values():
                node.state = "stopped" if node.state != "failed" else node.state
                if node.pump is not None:
                    node.pump.join(timeout=1.0)
        self.say("all nodes stopped")
        self._log.close()

    def status(self) -> dict[str, dict]:
        """Per node: state, pid, restarts."""
        with self._lock:
            return {
                n.spec.name: {"state": n.state, "pid": n.proc.pid if n.proc else None, "restarts": n.restarts}
                for n in self.nodes.values()
            }
