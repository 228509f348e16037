"""GridTicker: ticks on k / rate_hz whatever steps the clock takes; the lockstep barrier
(entries, answered) and the InputGate that makes a node's inputs the same in every run."""

import random

import pytest

from avalon_common.core.lockstep import GridTicker, InputGate, lockstep_answered, parse_lockstep_entry


def test_ticks_once_per_grid_point_from_control_period_steps():
    g = GridTicker(1.0)
    ticks = [g.due(0.1 * k) for k in range(0, 35)]  # /clock in 0.1 s steps, 0 .. 3.4 s
    assert [t for t in ticks if t is not None] == pytest.approx([0.0, 1.0, 2.0, 3.0])


def test_float_steps_do_not_lose_or_double_a_tick():
    g = GridTicker(5.0)
    t, got = 0.0, []
    for _ in range(1000):  # accumulated 0.1 steps drift below the grid points
        t += 0.1
        tick = g.due(t)
        if tick is not None:
            got.append(tick)
    # the first call reports the grid point 0.0 it falls after, then every 0.2 s to 100 s
    assert got[0] == 0.0 and len(got) == 501 and got[-1] == pytest.approx(100.0)
    assert all(abs(b - a - 0.2) < 1e-9 for a, b in zip(got, got[1:], strict=False))


def test_jump_reports_the_latest_grid_point_only():
    g = GridTicker(5.0)
    assert g.due(0.0) == 0.0
    assert g.due(3.37) == pytest.approx(3.2)  # a restart or a pause: one tick, on the grid
    assert g.due(3.39) is None


def test_bad_rate_is_refused():
    with pytest.raises(ValueError, match="rate_hz"):
        GridTicker(0.0)


def test_lockstep_entries_parse_with_periods():
    assert parse_lockstep_entry("control/actuators") == ("control/actuators", None)
    assert parse_lockstep_entry(" nav/heading_cmd@0.2") == ("nav/heading_cmd", 0.2)
    with pytest.raises(ValueError, match="period"):
        parse_lockstep_entry("mission/status@soon")
    with pytest.raises(ValueError, match="> 0"):
        parse_lockstep_entry("mission/status@0")
    with pytest.raises(ValueError, match="empty topic"):
        parse_lockstep_entry("@0.2")


def test_answered_every_period_and_every_p_seconds():
    assert not lockstep_answered(None, 0.3, None)
    assert not lockstep_answered(0.2, 0.3, None) and lockstep_answered(0.3, 0.3, None)
    # a 0.2 s node answers for t = 0.5 with its 0.4 tick, for t = 0.6 only with 0.6
    assert lockstep_answered(0.4, 0.5, 0.2) and not lockstep_answered(0.4, 0.6, 0.2)
    assert lockstep_answered(0.6, 0.6, 0.2)
    assert lockstep_answered(None, 0.1, 0.2)  # before its first grid tick
    assert not lockstep_answered(None, 1.0, 0.2)


def _producers(t_end=3.0, dt=0.1):
    """(topic, stamp, payload) a navigator at 5 Hz and a monitor every period send."""
    msgs = []
    for k in range(int(round(t_end / dt)) + 1):
        t = round(k * dt, 6)
        msgs.append(("health/status", t, f"health@{t:.1f}"))
        if k % 2 == 0:
            msgs.append(("nav/heading_cmd", t, f"hdg@{t:.1f}"))
    return msgs


@pytest.mark.parametrize("seed", range(5))
def test_gate_gives_every_tick_the_same_inputs_whatever_the_arrival_order(seed):
    """A consumer ticking at t_k (barrier t_{k-1}) sees the same messages whether the
    producers' messages come early (before the tick) or late (after the tick started)."""
    dt = 0.1
    msgs = _producers()

    def run(rng):
        gate = InputGate(["nav/heading_cmd@0.2", "health/status"])
        seen, log = {}, []
        queue = list(msgs)
        for k in range(1, 31):
            t, barrier = round(k * dt, 6), round((k - 1) * dt, 6)
            # everything up to the barrier has been sent; some of t_k's come early too
            while queue and queue[0][1] <= barrier + 1e-9:
                if rng.random() < 0.3:  # late: arrives after the tick began
                    break
                gate.offer(*queue.pop(0))
            while queue and queue[0][1] <= t + 1e-9 and rng.random() < 0.5:
                gate.offer(*queue.pop(0))  # early: the producer's t_k answer
            while gate.missing(barrier):  # the tick waits for the late ones
                gate.offer(*queue.pop(0))
            for topic, _stamp, payload in gate.release(barrier):
                seen[topic] = payload
            log.append((t, dict(seen)))
        return log

    a = run(random.Random(seed))
    b = run(random.Random(seed + 100))
    assert a == b
    # t = 0.7: the 0.2 s navigator's answer for the barrier 0.6 is its 0.6 message
    assert dict(a)[0.7] == {"health/status": "health@0.6", "nav/heading_cmd": "hdg@0.6"}
    assert dict(a)[0.6] == {"health/status": "health@0.5", "nav/heading_cmd": "hdg@0.4"}
    # the run starts without a barrier at 0: nothing gated is certain before one
    assert dict(a)[0.1] == {}
    assert dict(a)[0.2] == {"health/status": "health@0.1"}
    assert dict(a)[0.3] == {"health/status": "health@0.2", "nav/heading_cmd": "hdg@0.2"}


def test_gate_release_order_and_first_ticks():
    gate = InputGate(["a", "b@1.0"])
    assert gate.gated("a") and not gate.gated("c")
    assert gate.missing(None) == [] and gate.missing(0.0) == [] and gate.missing(0.1) == ["a"]
    gate.offer("b", 0.0, "b0")
    gate.offer("a", 0.0, "a0")
    assert gate.release(0.0) == []  # no barrier at t = 0
    gate.offer("a", 0.1, "a1")
    gate.offer("a", 0.2, "a2")
    assert gate.missing(0.1) == []
    assert gate.release(0.1) == [("a", 0.0, "a0"), ("a", 0.1, "a1")]  # b: not before 1 s
    assert gate.missing(1.0) == ["a", "b"]
    gate.offer("a", 0.15, "late")  # out of order: released with the next
    assert gate.release(None) == [("b", 0.0, "b0"), ("a", 0.15, "late"), ("a", 0.2, "a2")]
