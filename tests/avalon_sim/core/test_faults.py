"""Each fault kind shows on the faulted sensor's output as specified (thesis ch. 4.4)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from avalon_sim.core._rng import stream
from avalon_sim.core.errors import FaultError, ScenarioError
from avalon_sim.core.faults import FaultManager, FaultSpec
from avalon_sim.core.samples import (
    ActuatorCommand,
    ActuatorStateSample,
    AisReport,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    WindSample,
)
from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.simulation import Simulation

CMD = ActuatorCommand(0.0, 0.0, 1.2)


def _run(
    d: dict[str, Any],
    t_end: float,
    cmd: Callable[[float], ActuatorCommand] | None = None,
    sim: Simulation | None = None,
) -> list[Any]:
    sim = sim or Simulation(d)
    out: list[Any] = []
    while sim.t < t_end - 1e-9:
        out.extend(sim.step_control_period(cmd(sim.t) if cmd else CMD))
    return out


def _of(records: list[Any], cls: type, lo: float = -1.0, hi: float = math.inf) -> list[Any]:
    return [r for r in records if isinstance(r, cls) and lo <= r.stamp < hi]


def _faulted(scenario_dict, *faults: dict[str, Any], **sections: Any) -> dict[str, Any]:
    return scenario_dict(faults=list(faults), **sections)


def test_freeze_repeats_the_last_values(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "freeze", "target": "gps", "start_s": 5.0, "duration_s": 4.0},
        {"kind": "freeze", "target": "imu", "start_s": 5.0, "duration_s": 4.0},
    )
    recs = _run(d, 12.0)
    before = _of(recs, GpsFix, hi=5.0)[-1]
    during = _of(recs, GpsFix, 5.0, 9.0)
    assert len(during) >= 15
    assert {(f.lat, f.lon) for f in during} == {(before.lat, before.lon)}
    assert len({f.stamp for f in during}) == len(during)  # the stamp still advances
    vel_before = _of(recs, GpsVel, hi=5.0)[-1]
    assert {(v.vel_north, v.vel_east, v.sog, v.cog) for v in _of(recs, GpsVel, 5.0, 9.0)} == {
        (vel_before.vel_north, vel_before.vel_east, vel_before.sog, vel_before.cog)
    }
    imu_before = _of(recs, ImuSample, hi=5.0)[-1]
    fields = ("heading", "roll", "pitch", "yaw_rate", "accel_x", "accel_y", "accel_z")
    assert {tuple(getattr(s, f) for f in fields) for s in _of(recs, ImuSample, 5.0, 9.0)} == {
        tuple(getattr(imu_before, f) for f in fields)
    }
    after = _of(recs, GpsFix, 9.0)
    assert len({(f.lat, f.lon) for f in after}) == len(after)  # moving and noisy again


def test_random_walk_produces_wild_jumps(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "random_walk", "target": "gps_fix", "start_s": 10.0, "duration_s": 10.0},
        {
            "kind": "random_walk",
            "target": "imu",
            "start_s": 10.0,
            "duration_s": 10.0,
            "params": {"fields": ["heading"]},
        },
    )
    recs = _run(d, 20.0)

    def jumps(lo: float, hi: float) -> np.ndarray:
        fixes = _of(recs, GpsFix, lo, hi)
        lat = np.radians([f.lat for f in fixes]) * 6378137.0
        lon = np.radians([f.lon for f in fixes]) * 6378137.0 * math.cos(math.radians(46.5))
        return np.hypot(np.diff(lat), np.diff(lon))

    normal, wild = jumps(0.0, 10.0), jumps(10.0, 20.0)
    assert np.median(wild) > 5.0 * np.median(normal) and wild.max() > 10.0
    h_normal = np.abs(np.diff([s.heading for s in _of(recs, ImuSample, 2.0, 10.0)]))
    h_wild = np.abs(np.angle(np.exp(1j * np.diff([s.heading for s in _of(recs, ImuSample, 10.0, 20.0)]))))
    assert np.median(h_wild) > 10.0 * np.median(h_normal)
    roll_wild = np.abs(np.diff([s.roll for s in _of(recs, ImuSample, 10.0, 20.0)]))
    assert roll_wild.max() < 0.05  # fields restricted: roll is untouched
    assert all(0.0 <= s.heading < 2 * math.pi for s in _of(recs, ImuSample))


def test_zero_output_is_exactly_zero(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "zero", "target": "wind", "start_s": 4.0, "duration_s": 3.0},
        {"kind": "zero", "target": "gps", "start_s": 4.0, "duration_s": 3.0},
    )
    recs = _run(d, 10.0)
    during = _of(recs, WindSample, 4.0, 7.0)
    assert len(during) == 12 and all(w.angle == 0.0 and w.speed == 0.0 for w in during)
    assert all(f.lat == 0.0 and f.lon == 0.0 for f in _of(recs, GpsFix, 4.0, 7.0))
    assert all(v.sog == 0.0 and v.cog == 0.0 and v.vel_north == 0.0 for v in _of(recs, GpsVel, 4.0, 7.0))
    assert all(w.speed > 0.0 for w in _of(recs, WindSample, 7.0))


def test_dropout_emits_nothing(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "dropout", "target": "gps_vel", "start_s": 3.0, "duration_s": 4.0},
        {"kind": "dropout", "target": "actuators", "start_s": 3.0, "duration_s": 4.0},
    )
    recs = _run(d, 10.0)
    assert _of(recs, GpsVel, hi=3.0) and _of(recs, GpsVel, 7.0)
    assert not _of(recs, GpsVel, 3.0, 7.0) and not _of(recs, ActuatorStateSample, 3.0, 7.0)
    assert len(_of(recs, GpsFix, 3.0, 7.0)) == 20  # the other GPS output is unaffected


def test_ais_dropout(scenario_dict) -> None:
    ship = {"mmsi": 227000001, "course_deg": 0.0, "speed_kn": 25.0, "start": {"x_m": 0.0, "y_m": 500.0}}
    d = _faulted(
        scenario_dict,
        {"kind": "dropout", "target": "ais", "start_s": 10.0, "duration_s": 10.0},
        traffic={"ships": [ship]},
    )
    recs = _run(d, 30.0)
    assert _of(recs, AisReport, hi=10.0) and _of(recs, AisReport, 20.0)
    assert not _of(recs, AisReport, 10.0, 20.0)


def test_blocked_rudder_stays_at_its_angle(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "rudder_blocked", "target": "rudder_left", "start_s": 2.0, "params": {"angle_deg": 12.0}},
        sensors={"actuators": {"angle_noise_deg": 0.0}},
    )
    cmd = lambda t: ActuatorCommand(0.3 * math.sin(t), 0.3 * math.sin(t), 1.2)  # noqa: E731
    sim = Simulation(d)
    recs = _run(d, 12.0, cmd, sim)
    stuck = _of(recs, ActuatorStateSample, 2.0)
    assert {s.rudder_left for s in stuck} == {math.radians(12.0)}
    assert np.ptp([s.cmd_rudder_left for s in stuck]) > 0.4  # the command keeps moving
    assert np.ptp([s.rudder_right for s in stuck]) > 0.4  # the other rudder follows it
    assert sim.truth.actuators.rudder_left == math.radians(12.0)
    assert sim.truth.blocked == (("rudder_left", math.radians(12.0)),)
    ev = [e for e in recs if isinstance(e, FaultEvent)]
    assert [(e.kind, e.phase, e.stamp) for e in ev] == [("rudder_blocked", "start", 2.0)]


def test_blocked_rudder_without_angle_sticks_where_it_is_and_releases(scenario_dict) -> None:
    d = _faulted(
        scenario_dict,
        {"kind": "rudder_blocked", "target": "rudder_right", "start_s": 1.0, "duration_s": 3.0},
        sensors={"actuators": {"angle_noise_deg": 0.0}},
    )
    recs = _run(d, 8.0, lambda t: ActuatorCommand(0.0, 0.2 if t < 1.0 else -0.2, 1.2))
    during = _of(recs, ActuatorStateSample, 1.0 + 0.1, 4.0)
    pinned = {s.rudder_right for s in during}
    assert len(pinned) == 1 and 0.0 < pinned.pop() <= 0.2
    assert _of(recs, ActuatorStateSample, 7.0)[-1].rudder_right == pytest.approx(-0.2)
    phases = [(e.phase, e.stamp) for e in recs if isinstance(e, FaultEvent)]
    assert phases == [("start", 1.0), ("end", 4.0)]


def test_node_kill_is_an_event_for_the_launcher(scenario_dict) -> None:
    d = _faulted(scenario_dict, {"kind": "node_kill", "target": "sailor", "start_s": 3.0})
    recs = _run(d, 6.0)
    ev = [e for e in recs if isinstance(e, FaultEvent)]
    assert len(ev) == 1 and (ev[0].kind, ev[0].target, ev[0].phase, ev[0].stamp) == (
        "node_kill",
        "sailor",
        "start",
        3.0,
    )


def test_runtime_injection_and_clear(scenario_dict) -> None:
    sim = Simulation(scenario_dict())
    _run({}, 2.0, sim=sim)
    fid = sim.inject_fault("zero", "imu")  # now
    recs = _run({}, 4.0, sim=sim)
    assert recs[0] == FaultEvent(2.0, fid, "zero", "imu", "start", ())
    assert all(s.heading == 0.0 and s.accel_z == 0.0 for s in _of(recs, ImuSample))
    assert sim.truth.active_faults == ((fid, "zero", "imu"),)
    sim.clear_fault(fid)
    recs = _run({}, 6.0, sim=sim)
    assert isinstance(recs[0], FaultEvent) and recs[0].phase == "end"
    assert all(s.accel_z < -9.0 for s in _of(recs, ImuSample))
    later = sim.inject_fault("dropout", "wind", start=7.0, duration=1.0)
    recs = _run({}, 9.0, sim=sim)
    assert not _of(recs, WindSample, 7.0, 8.0) and _of(recs, WindSample, 8.0)
    assert later == fid + 1
    sim.inject_fault("freeze", "gps", start=10.0)
    assert sim.clear_faults("gps") and not sim.faults.active(10.0)
    with pytest.raises(FaultError, match="before the current time"):
        sim.inject_fault("zero", "imu", start=1.0)


@pytest.mark.parametrize(
    "kind,target,params,msg",
    [
        ("melt", "gps", {}, "unknown fault kind"),
        ("freeze", "sonar", {}, "unknown sensor target"),
        ("freeze", "ais", {}, "only supports dropout"),
        ("rudder_blocked", "keel", {}, "rudder_left or rudder_right"),
        ("random_walk", "imu", {"colour": 1}, "unknown param 'colour'"),
        ("zero", "imu", {"fields": ["lat"]}, "unknown field 'lat'"),
    ],
)
def test_bad_faults_raise_one_line(kind: str, target: str, params: dict[str, Any], msg: str) -> None:
    fm = FaultManager([], stream(0, "f"))
    with pytest.raises(FaultError, match=msg) as e:
        fm.inject(kind, target, 0.0, math.inf, params)
    assert "\n" not in str(e.value)


def test_scenario_fault_errors_name_the_entry(scenario_dict) -> None:
    d = scenario_dict(
        faults=[
            {"kind": "freeze", "target": "gps", "start_s": 1.0},
            {"kind": "freeze", "target": "radar", "start_s": 1.0},
        ]
    )
    with pytest.raises(ScenarioError, match=r"faults\[1\]\.target: .*radar"):
        load_scenario(d)


def test_fault_manager_applies_freeze_to_a_sample_stream() -> None:
    fm = FaultManager([FaultSpec("freeze", "wind", 1.0, 1.0)], stream(0, "f"))
    outs = [fm.apply(WindSample(0.25 * i, 0.1 * i, float(i))) for i in range(12)]
    assert [o.angle for o in outs[4:8]] == [outs[3].angle] * 4  # type: ignore[union-attr]
    assert outs[8].speed == 8.0  # type: ignore[union-attr]
