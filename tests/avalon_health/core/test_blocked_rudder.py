"""Blocked-rudder detection: located within 2 s with the angle within 1 deg, no false alarm
from servo lag, rate limit, end stops or noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_health.core.blocked_rudder import BlockedRudderConfig, BlockedRudderDetector, RudderTracker
from avalon_health.core.common import HealthError

DT = 0.1  # actuator state at 10 Hz
LIMIT = 0.52


def servo_run(
    commands: np.ndarray,
    rate: float = 0.8,
    tau: float = 0.1,
    noise: float = 0.003,
    block: dict[str, tuple[float, float, float]] | None = None,
    seed: int = 0,
):
    """Simulated twin servos (slew limit ``rate`` rad/s, lag ``tau`` s, end stops, noisy
    angle sensor) following ``commands`` [n, 2]; ``block`` maps side -> (t_from, t_to,
    angle). Returns measured angles [n, 2]."""
    rng = np.random.default_rng(seed)
    n = commands.shape[0]
    pos = np.zeros(2)
    meas = np.zeros((n, 2))
    for k in range(n):
        t = k * DT
        target = np.clip(commands[k], -LIMIT, LIMIT)
        step = (target - pos) * (1 - math.exp(-DT / tau))
        pos = pos + np.clip(step, -rate * DT, rate * DT)
        for j, side in enumerate(("left", "right")):
            if block and side in block:
                t0, t1, angle = block[side]
                if t0 <= t < t1:
                    pos[j] = angle
        meas[k] = pos + rng.normal(0.0, noise, 2)
    return meas


def controller_commands(duration: float, seed: int = 0, amp: float = 0.25) -> np.ndarray:
    """A heading controller's rudder output: smooth random wandering plus occasional
    steps (tacks) beyond the end stops; both rudders get the same command."""
    rng = np.random.default_rng(seed)
    n = int(duration / DT)
    k = 30
    smooth = np.convolve(rng.normal(0, 1, n + k), np.ones(k) / k, mode="same")[:n]
    c = amp * smooth / max(np.std(smooth), 1e-9) * 0.5
    tacks = rng.random(n) < 1.0 / 300.0  # a tack every ~30 s
    hold = np.zeros(n)
    for i in np.flatnonzero(tacks):
        hold[i : i + 40] = rng.choice([-0.7, 0.7])  # hard over, beyond the end stop
    c = np.where(hold != 0, hold, c)
    return np.stack([c, c], axis=1)


def feed(det: BlockedRudderDetector, cmds: np.ndarray, meas: np.ndarray):
    events = []
    for k in range(cmds.shape[0]):
        events += det.update(k * DT, cmds[k, 0], cmds[k, 1], meas[k, 0], meas[k, 1])
    return events


def test_left_rudder_blocked_at_plus_10_deg_located_within_2_s():
    n = int(200.0 / DT)
    t = np.arange(n) * DT
    c = 0.2 * np.sin(2 * np.pi * t / 12.0)  # steering around a course
    cmds = np.stack([c, c], axis=1)
    t_block = 100.0
    meas = servo_run(cmds, block={"left": (t_block, math.inf, math.radians(10.0))})
    det = BlockedRudderDetector()
    events = feed(det, cmds, meas)
    blocked = [e for e in events if e.to_state == "blocked"]
    assert len(blocked) == 1 and blocked[0].source == "rudder/left"
    assert 0.0 < blocked[0].t - t_block < 2.0
    st = det.status()
    assert st.left.blocked and not st.right.blocked
    assert abs(st.left.angle - math.radians(10.0)) < math.radians(1.0)
    side, angle, since = st.blocked[0]
    assert side == "left" and since <= blocked[0].t and since >= t_block - 1.0


def test_right_rudder_blocked_mid_course_under_a_real_looking_command():
    cmds = controller_commands(400.0, seed=3)
    meas = servo_run(cmds, block={"right": (200.0, math.inf, math.radians(10.0))}, seed=4)
    det = BlockedRudderDetector()
    events = feed(det, cmds, meas)
    blocked = [e for e in events if e.to_state == "blocked"]
    assert [e.source for e in blocked] == ["rudder/right"]
    # the command moved away from +10 deg by more than the tolerance soon after 200 s
    off = (
        np.flatnonzero(
            (np.arange(cmds.shape[0]) * DT >= 200.0) & (np.abs(cmds[:, 1] - math.radians(10.0)) > 0.1)
        )[0]
        * DT
    )
    assert blocked[0].t - max(off, 200.0) < 2.0
    assert abs(det.status().right.angle - math.radians(10.0)) < math.radians(1.0)


def test_no_false_alarm_for_an_hour_of_nominal_steering_with_a_slow_servo():
    cmds = controller_commands(3600.0, seed=7)
    # a servo slower (0.5 rad/s) and laggier (0.2 s) than the reference model assumes
    meas = servo_run(cmds, rate=0.5, tau=0.2, noise=0.004, seed=8)
    det = BlockedRudderDetector()
    assert feed(det, cmds, meas) == []


def test_freed_rudder_clears():
    n = int(120.0 / DT)
    t = np.arange(n) * DT
    c = 0.25 * np.sin(2 * np.pi * t / 10.0)
    cmds = np.stack([c, c], axis=1)
    meas = servo_run(cmds, block={"left": (30.0, 60.0, -0.15)})
    det = BlockedRudderDetector()
    events = feed(det, cmds, meas)
    assert [e.to_state for e in events] == ["blocked", "ok"]
    assert 60.0 < events[1].t < 66.0
    assert not det.status().left.blocked


def test_estimate_refines_while_blocked():
    tr = RudderTracker("left")
    for k in range(100):
        tr.update(k * DT, 0.0, 0.0)
    for k in range(100, 200):
        tr.update(k * DT, -0.3, 0.2 + (0.01 if k % 2 else -0.01))
    assert tr.blocked and tr.angle == pytest.approx(0.2, abs=0.005)


def test_bad_side_and_config():
    with pytest.raises(HealthError, match="side"):
        RudderTracker("middle")
    with pytest.raises(HealthError, match="tolerance_rad"):
        BlockedRudderConfig(tolerance_rad=0.0)
