"""AIS tracker: plausibility filter, static merge, dead reckoning, ITU-R M.1371 timeouts."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from avalon_common.core.ais import AisReport
from avalon_nav.core.tracker import (
    KNOT,
    AisFields,
    ContactTracker,
    TrackerParams,
    expected_interval_s,
    tracker_report,
)
from datafiles import DATA

LAT0, LON0 = 47.0, 8.0
M_PER_DEG = 111_320.0


def pos(frame, x: float, y: float):
    return frame.to_geodetic(x, y)


def report(frame, mmsi=211000001, t=0.0, x=1000.0, y=0.0, sog=5.0, cog=0.0, **kw) -> AisReport:
    lat, lon = pos(frame, x, y)
    kw.setdefault("msg_type", 1)
    return AisReport(mmsi=mmsi, stamp=t, lat_deg=lat, lon_deg=lon, sog_mps=sog, cog_rad=cog, **kw)


def test_accept_and_dead_reckon(frame):
    tr = ContactTracker(frame)
    assert tr.update(report(frame, t=100.0, x=1000.0, y=200.0, sog=5.0, cog=math.radians(90.0))) == "accepted"
    c = tr.contacts(110.0)[0]
    x, y = c.position_at(110.0)
    assert x == pytest.approx(1000.0, abs=1e-6)
    assert y == pytest.approx(250.0, abs=1e-6)  # 10 s east at 5 m/s
    arr = tr.arrays(110.0)
    assert arr.pos[0] == pytest.approx([1000.0, 250.0], abs=1e-6)
    assert arr.vel[0] == pytest.approx([0.0, 5.0], abs=1e-9)


def test_velocity_from_track_when_sog_not_available(frame):
    tr = ContactTracker(frame)
    tr.update(report(frame, t=0.0, x=0.0, y=1000.0, sog=5.0, cog=0.0))
    # Second report: SOG "not available" (102.3 kn) and COG 360 deg (not available).
    r = report(frame, t=10.0, x=30.0, y=1000.0, sog=102.3 * KNOT, cog=2 * math.pi)
    assert tr.update(r) == "accepted"
    assert tr.counters["sog_not_available"] == 1
    c = tr.get(211000001)
    assert c.vx == pytest.approx(3.0, abs=1e-6) and c.vy == pytest.approx(0.0, abs=1e-6)
    assert math.isnan(c.sog) and math.isnan(c.cog)


def test_static_data_merged_before_and_after_position(frame):
    tr = ContactTracker(frame)
    assert (
        tr.update(
            AisReport(
                mmsi=211000002, stamp=0.0, msg_type=5, length_m=80.0, beam_m=12.0, name="NORDIC STAR@@@"
            )
        )
        == "static_merged"
    )
    tr.update(report(frame, mmsi=211000002, t=1.0))
    c = tr.get(211000002)
    assert (c.length, c.beam, c.name) == (80.0, 12.0, "NORDIC STAR")
    assert c.radius_m(tr.params) == pytest.approx(0.5 * math.hypot(80.0, 12.0))
    # Class B: position (18) first, then static part A (name) and part B (size), type 24.
    tr.update(report(frame, mmsi=211000003, t=2.0, msg_type=18))
    assert tr.get(211000003).radius_m(tr.params) == tr.params.default_radius_class_b_m
    tr.update(AisReport(mmsi=211000003, stamp=3.0, msg_type=24, name="SEA JAY"))
    tr.update(AisReport(mmsi=211000003, stamp=4.0, msg_type=24, length_m=9.0, beam_m=3.0))
    c = tr.get(211000003)
    assert (c.name, c.length, c.beam) == ("SEA JAY", 9.0, 3.0)


def test_expected_intervals_follow_itu_r_m1371():
    assert expected_interval_s(1, 0.0, False) == 180.0  # at anchor
    assert expected_interval_s(5, 1.0 * KNOT, False) == 180.0  # moored, slow
    assert expected_interval_s(1, 5.0 * KNOT, False) == 10.0  # anchored but moving > 3 kn
    assert expected_interval_s(0, 10.0 * KNOT, False) == 10.0
    assert expected_interval_s(0, 20.0 * KNOT, False) == 6.0
    assert expected_interval_s(0, 30.0 * KNOT, False) == 2.0
    assert expected_interval_s(15, 1.0 * KNOT, True) == 180.0  # class B slow
    assert expected_interval_s(15, 6.0 * KNOT, True) == 30.0


def test_timeout_depends_on_status_and_speed(frame):
    tr = ContactTracker(frame, TrackerParams(timeout_factor=3.0, min_timeout_s=30.0))
    tr.update(report(frame, mmsi=211000010, t=0.0, sog=10.0 * KNOT))  # 10 s interval -> 30 s
    tr.update(report(frame, mmsi=211000011, t=0.0, x=2000.0, sog=0.0, nav_status=1))  # anchored: 540 s
    assert {c.mmsi for c in tr.contacts(29.0)} == {211000010, 211000011}
    assert {c.mmsi for c in tr.contacts(31.0)} == {211000011}
    assert {c.mmsi for c in tr.contacts(539.0)} == {211000011}
    assert tr.contacts(541.0) == []
    assert tr.counters["dropped_timeout"] == 2


@pytest.mark.parametrize(
    "kw, reason",
    [
        (dict(lat_deg=math.nan), "not_available"),
        (dict(lat_deg=91.0), "not_available"),
        (dict(lon_deg=181.0), "not_available"),
        (dict(lat_deg=-95.0), "out_of_range"),
        (dict(lon_deg=200.0), "out_of_range"),
        (dict(sog_mps=150.0 * KNOT), "sog_out_of_range"),
        (dict(sog_mps=-1.0), "sog_out_of_range"),
        (dict(mmsi=0), "bad_mmsi"),
        (dict(mmsi=1_000_000_000), "bad_mmsi"),
        (dict(msg_type=8), "unknown_type"),
    ],
)
def test_plausibility_filter_rejects_and_counts(frame, kw, reason):
    tr = ContactTracker(frame)
    base = dict(mmsi=211000001, msg_type=1, stamp=0.0, lat_deg=47.01, lon_deg=8.0, sog_mps=3.0, cog_rad=0.0)
    base.update(kw)
    assert tr.update(AisReport(**base)) == reason
    assert tr.counters[reason] == 1 and tr.counters["accepted"] == 0 and len(tr) == 0


def test_position_jump_rejected_then_track_reset_on_consistent_reports(frame):
    tr = ContactTracker(frame, TrackerParams(max_speed_mps=50 * KNOT, jump_slack_m=100.0))
    tr.update(report(frame, t=0.0, x=1000.0, y=0.0))
    # 10 s later 5 km away: 500 m/s, impossible.
    assert tr.update(report(frame, t=10.0, x=6000.0, y=0.0)) == "position_jump"
    assert tr.get(211000001).x == pytest.approx(1000.0, abs=1e-6)
    # A plausible report on the old track is fine.
    assert tr.update(report(frame, t=20.0, x=1100.0, y=0.0)) == "accepted"
    # Two consistent reports far away: the old track was the wrong one.
    assert tr.update(report(frame, t=30.0, x=9000.0, y=0.0)) == "position_jump"
    assert tr.update(report(frame, t=40.0, x=9050.0, y=0.0)) == "accepted"
    assert tr.counters["position_jump"] == 2 and tr.counters["track_reset"] == 1
    assert tr.get(211000001).x == pytest.approx(9050.0, abs=1e-6)


def test_own_echo_by_position_and_by_mmsi(frame):
    tr = ContactTracker(frame, TrackerParams(own_echo_radius_m=10.0, own_mmsi=211999999))
    tr.set_own_position(500.0, 500.0, 0.0)
    assert tr.update(report(frame, t=0.0, x=505.0, y=503.0)) == "own_echo"
    assert tr.update(report(frame, mmsi=211999999, t=0.0, x=2000.0)) == "own_echo"
    assert tr.update(report(frame, t=1.0, x=530.0, y=500.0)) == "accepted"  # 30 m away: real
    assert tr.counters["own_echo"] == 2


def test_contact_beyond_vhf_range_rejected(frame):
    tr = ContactTracker(frame, TrackerParams(max_range_m=100_000.0))
    tr.set_own_position(0.0, 0.0, 0.0)
    assert tr.update(report(frame, x=150_000.0)) == "too_far"
    assert tr.update(report(frame, x=90_000.0)) == "accepted"


def test_set_frame_moves_contacts_to_the_new_origin(frame, make_frame):
    tr = ContactTracker(frame)
    tr.update(report(frame, t=0.0, x=1000.0, y=500.0))
    lat0, lon0 = frame.to_geodetic(200.0, 100.0)
    tr.set_frame(make_frame(lat0, lon0))
    c = tr.get(211000001)
    assert (c.x, c.y) == (pytest.approx(800.0, abs=0.5), pytest.approx(400.0, abs=0.5))


def test_stale_report_ignored(frame):
    tr = ContactTracker(frame)
    tr.update(report(frame, t=10.0))
    assert tr.update(report(frame, t=5.0, x=1001.0)) == "stale"


def _reports_from_log(path: Path):
    from pyais.stream import FileReaderStream

    out = []
    for i, msg in enumerate(FileReaderStream(str(path))):
        d = msg.decode().asdict()
        t = float(i)  # the log has no time stamps: one message per second
        mt = int(d["msg_type"])
        length = beam = math.nan
        if d.get("to_bow") is not None:
            length = float(d["to_bow"] + d["to_stern"])
            beam = float(d["to_port"] + d["to_starboard"])
        sog = d.get("speed")
        cog = d.get("course")
        hdg = d.get("heading")
        st = d.get("status")
        out.append(
            AisReport(
                mmsi=int(d["mmsi"]),
                stamp=t,
                msg_type=mt,
                lat_deg=float(d["lat"]) if d.get("lat") is not None else math.nan,
                lon_deg=float(d["lon"]) if d.get("lon") is not None else math.nan,
                sog_mps=float(sog) * KNOT if sog is not None else math.nan,
                cog_rad=math.radians(float(cog)) if cog is not None else math.nan,
                heading_rad=math.radians(float(hdg)) if hdg is not None else math.nan,
                nav_status=int(st) if st is not None else 15,
                length_m=length,
                beam_m=beam,
                name=str(d.get("shipname") or ""),
            )
        )
    return out


def test_real_ais_log(make_frame):
    path = DATA / "ais" / "signalk-nais300-merrimac.log"
    reps = _reports_from_log(path)
    frame = make_frame(53.15, 5.40)
    tr = ContactTracker(frame)
    tr.set_own_position(0.0, 0.0, 0.0)
    outcomes = [tr.update(r) for r in reps]
    n_na = sum(1 for r in reps if r.msg_type in (1, 2, 3, 18) and (r.lat_deg == 91.0 or r.lon_deg == 181.0))
    n_other = sum(1 for r in reps if r.msg_type not in (1, 2, 3, 4, 5, 9, 18, 19, 21, 24, 27))
    n_static = sum(1 for r in reps if r.msg_type == 5)
    assert n_na > 0 and n_other > 0 and n_static > 0  # the log really has these cases
    assert tr.counters["not_available"] == n_na
    assert tr.counters["unknown_type"] == n_other
    assert tr.counters["static_merged"] == n_static
    assert tr.counters["received"] == len(reps) == len(outcomes)
    assert tr.counters["too_far"] >= 1  # the log has a bogus position near 11N 1W
    rejected = sum(
        v
        for k, v in tr.counters.items()
        if k
        not in (
            "received",
            "accepted",
            "static_merged",
            "dropped_timeout",
            "track_reset",
            "sog_not_available",
        )
    )
    assert tr.counters["accepted"] + tr.counters["static_merged"] + rejected == len(reps)
    live = tr.contacts(reps[-1].stamp)
    assert len(live) >= 5
    for c in live:  # every contact is in the harbour area, none at the "not available" corner
        assert math.hypot(c.x, c.y) < 50_000.0
    named = [c for c in live if c.name and math.isfinite(c.length)]
    assert named, "type 5 static data should be merged into some position contact"


def test_tracker_report_of_a_message():
    nan = math.nan
    pos = AisFields(
        mmsi=211000001,
        msg_type=1,
        class_b=False,
        has_position=True,
        lat_deg=46.5,
        lon_deg=-4.0,
        sog_mps=5.0,
        cog_rad=1.0,
        heading_rad=1.1,
        nav_status=0,
        length_m=nan,
        beam_m=nan,
        dim_to_bow_m=60.0,
        dim_to_stern_m=40.0,
        dim_to_port_m=8.0,
        dim_to_starboard_m=nan,
        name="X",
    )
    r = tracker_report(pos, 12.5)
    assert (r.stamp, r.msg_type, r.lat_deg, r.sog_mps, r.length_m) == (12.5, 1, 46.5, 5.0, 100.0)
    assert math.isnan(r.beam_m)  # one side of the antenna unknown: no beam
    # no position: the coordinates are dropped and a class B report is typed static (24)
    static = tracker_report(AisFields(**{**pos.__dict__, "has_position": False, "class_b": True}), 13.0)
    assert static.msg_type == 24 and math.isnan(static.lat_deg) and not static.has_position
