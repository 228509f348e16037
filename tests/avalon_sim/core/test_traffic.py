"""AIS traffic: report intervals (ITU-R M.1371), static data, loss, ship kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.geodesy import LocalFrame
from avalon_sim.core._rng import stream
from avalon_sim.core.errors import TrafficError
from avalon_sim.core.samples import AisReport
from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.traffic import (
    KNOT,
    NAV_AT_ANCHOR,
    ShipChange,
    ShipSpec,
    Traffic,
    class_a_interval,
    class_b_interval,
)

FRAME = LocalFrame(46.5, -4.0)


def _run(
    ships: list[ShipSpec], t_end: float, seed: int = 1, loss: float = 0.0
) -> tuple[Traffic, list[AisReport]]:
    tr = Traffic(ships, FRAME, stream(seed, "traffic"), loss_probability=loss)
    out: list[AisReport] = []
    for t in np.arange(1.0, t_end + 1e-9, 1.0):
        out.extend(tr.advance_to(float(t)))
    return tr, out


def _ship(mmsi: int, kn: float, cls: str = "A", **kw: object) -> ShipSpec:
    return ShipSpec(
        mmsi=mmsi,
        name=f"S{mmsi}",
        x0=0.0,
        y0=0.0,
        course=math.radians(90),
        speed=kn * KNOT,
        ais_class=cls,
        **kw,
    )  # type: ignore[arg-type]


def _intervals(msgs: list[AisReport], mmsi: int, types: tuple[int, ...]) -> np.ndarray:
    return np.diff([m.stamp for m in msgs if m.mmsi == mmsi and m.msg_type in types])


@pytest.mark.parametrize("kn,expected", [(10.0, 10.0), (18.0, 6.0), (25.0, 2.0)])
def test_class_a_interval_depends_on_speed(kn: float, expected: float) -> None:
    _, msgs = _run([_ship(201000001, kn)], 300.0)
    iv = _intervals(msgs, 201000001, (1,))
    assert len(iv) > 10
    assert iv == pytest.approx(np.full(len(iv), expected), abs=1e-6)


def test_class_a_turning_reports_faster_and_at_once() -> None:
    # 10 kn: 10 s; from t=100 s a slow 90 deg turn (0.5 deg/s, 180 s) -> 3 1/3 s
    ship = _ship(
        201000002,
        10.0,
        changes=(ShipChange(t_s=100.0, course=math.radians(180), turn_rate=math.radians(0.5)),),
    )
    _, msgs = _run([ship], 400.0)
    st = np.array([m.stamp for m in msgs if m.msg_type == 1])
    turning = np.diff(st[(st > 105.0) & (st < 275.0)])
    # 3 1/3 s slots on a 0.1 s tick grid: each interval within one tick, exact on average
    assert np.abs(turning - 10.0 / 3.0).max() <= 0.1 + 1e-9
    assert turning.mean() == pytest.approx(10.0 / 3.0, abs=0.01)
    after = np.diff(st[st > 300.0])
    assert after == pytest.approx(np.full(len(after), 10.0), abs=1e-6)
    first_in_turn = st[st >= 100.0][0]
    # the shorter interval applies at once: no waiting out the rest of the 10 s slot
    assert first_in_turn <= max(100.0, st[st < 100.0][-1] + 10.0 / 3.0) + 0.1 + 1e-9
    rots = [m.rot_rad_s for m in msgs if m.msg_type == 1 and 110 < m.stamp < 270]
    assert rots and all(r == pytest.approx(math.radians(0.5)) for r in rots)


def test_class_a_anchored_every_three_minutes() -> None:
    _, msgs = _run([_ship(201000003, 0.0, nav_status=NAV_AT_ANCHOR)], 1000.0)
    iv = _intervals(msgs, 201000003, (1,))
    assert len(iv) >= 4 and iv == pytest.approx(np.full(len(iv), 180.0), abs=1e-6)
    assert all(m.nav_status == NAV_AT_ANCHOR for m in msgs if m.msg_type == 1)


def test_class_b_every_30_s_and_static_every_6_min() -> None:
    a, b = _ship(201000004, 12.0), _ship(201000005, 6.0, "B", ship_type=36, length_m=11.0, beam_m=3.5)
    _, msgs = _run([a, b], 1500.0)
    iv_b = _intervals(msgs, 201000005, (18,))
    assert iv_b == pytest.approx(np.full(len(iv_b), 30.0), abs=1e-6)
    assert not [m for m in msgs if m.mmsi == 201000005 and m.msg_type == 1]
    static_a = [m for m in msgs if m.mmsi == 201000004 and m.msg_type == 5]
    assert np.diff([m.stamp for m in static_a]) == pytest.approx([360.0] * (len(static_a) - 1))
    assert len(static_a) >= 4 and static_a[0].name == "S201000004" and static_a[0].length_m == 100.0
    part_a = [m for m in msgs if m.mmsi == 201000005 and m.msg_type == 24 and m.part == 0]
    part_b = [m for m in msgs if m.mmsi == 201000005 and m.msg_type == 24 and m.part == 1]
    assert len(part_a) == len(part_b) >= 4
    assert np.diff([m.stamp for m in part_a]) == pytest.approx([360.0] * (len(part_a) - 1))
    assert part_a[0].name == "S201000005" and part_b[0].ship_type == 36 and part_b[0].beam_m == 3.5
    assert math.isnan(part_a[0].lat_deg)
    assert class_b_interval(1.0 * KNOT) == 180.0 and class_a_interval(15 * KNOT, True, 0) == 2.0


def test_message_loss_rate() -> None:
    ships = [_ship(201000010 + i, 25.0) for i in range(3)]
    tr, msgs = _run(ships, 2000.0, loss=0.3)
    assert tr.sent > 2500
    assert tr.lost / tr.sent == pytest.approx(0.3, abs=0.04)
    assert len(msgs) == tr.sent - tr.lost
    _, none_lost = _run(ships, 200.0, loss=0.0)
    assert len(none_lost) > 0


def test_ship_kinematics_position_and_quantisation() -> None:
    ship = ShipSpec(mmsi=201000020, name="K", x0=100.0, y0=-200.0, course=math.radians(30), speed=5.0)
    tr, msgs = _run([ship], 100.0)
    truth = tr.truth()[0]
    assert truth.x == pytest.approx(100.0 + 500.0 * math.cos(math.radians(30)), abs=1e-6)
    assert truth.y == pytest.approx(-200.0 + 500.0 * math.sin(math.radians(30)), abs=1e-6)
    pos = [m for m in msgs if m.msg_type == 1]
    last = pos[-1]
    x, y = FRAME.to_ned(last.lat_deg, last.lon_deg)
    t = last.stamp
    assert x == pytest.approx(100.0 + 5.0 * t * math.cos(math.radians(30)), abs=0.3)
    assert y == pytest.approx(-200.0 + 5.0 * t * math.sin(math.radians(30)), abs=0.3)
    assert round(last.sog_mps / KNOT, 1) == pytest.approx(last.sog_mps / KNOT, abs=1e-9)  # 0.1 kn
    assert last.sog_mps == pytest.approx(5.0, abs=0.05 * KNOT + 1e-9)
    assert last.cog_rad == pytest.approx(math.radians(30), abs=math.radians(0.05) + 1e-12)
    assert last.heading_rad == pytest.approx(math.radians(30))


def test_speed_and_course_changes_at_given_times() -> None:
    ship = _ship(
        201000021,
        10.0,
        changes=(
            ShipChange(t_s=50.0, course=math.radians(0), speed=2.0, turn_rate=math.radians(3.0), accel=0.2),
        ),
    )
    tr = Traffic([ship], FRAME, stream(1, "t"))
    tr.advance_to(50.0)
    assert tr.truth()[0].course == pytest.approx(math.radians(90))
    tr.advance_to(60.0)
    assert tr.truth()[0].course == pytest.approx(math.radians(60), abs=1e-6)  # turning to port
    tr.advance_to(200.0)
    s = tr.truth()[0]
    assert s.course == pytest.approx(0.0, abs=1e-9) and s.speed == pytest.approx(2.0)


def test_invalid_ships_raise() -> None:
    with pytest.raises(TrafficError, match="duplicate mmsi"):
        Traffic([_ship(201000030, 5.0), _ship(201000030, 6.0)], FRAME, stream(0, "t"))
    with pytest.raises(TrafficError, match="ais_class"):
        Traffic([_ship(201000031, 5.0, "C")], FRAME, stream(0, "t"))


def test_passes_through_places_the_ship_on_its_encounter(scenario_dict) -> None:
    d = scenario_dict(
        traffic={
            "ships": [
                {
                    "mmsi": 227000009,
                    "name": "X",
                    "course_deg": 45.0,
                    "speed_kn": 10.0,
                    "passes_through": {"x_m": 100.0, "y_m": 50.0, "t_s": 60.0},
                }
            ]
        }
    )
    sc = load_scenario(d)
    tr = Traffic(sc.traffic.ships, FRAME, stream(0, "t"))
    tr.advance_to(60.0)
    s = tr.truth()[0]
    assert (s.x, s.y) == pytest.approx((100.0, 50.0), abs=1e-6)
