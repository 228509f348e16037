"""Measured polar from a real NMEA log: true wind from the log's own lines, the motoring
verdict on signalk-plaka.log (a yacht mostly under engine), binning and the qtVlm CSV."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from avalon_tools.core.polar_log import (
    KNOT,
    MotoringRule,
    Segment,
    WindSamples,
    bin_polar,
    classify,
    judge,
    polar_csv,
    sample_mask,
    samples_from_nmea,
    true_wind_from_apparent,
    true_wind_over_ground,
)
from datafiles import DATA

PLAKA = DATA / "nmea" / "signalk-plaka.log"


@pytest.fixture(scope="module")
def plaka():
    s = samples_from_nmea(PLAKA)
    return s, judge(s)


def test_true_wind_from_apparent_matches_hand_computation_on_a_plaka_line():
    # $IIVHW,,T,,M,06.11,N,11.31,K*51 then $IIMWV,338,R,13.41,N,A*2C (the log's first cycle).
    # By hand: forward 13.41 cos 22 - 6.11 = 6.3235 kn, sideways -13.41 sin 22 = -5.0235 kn
    # -> TWS 8.076 kn, TWA -38.46 deg (from port). The log's own VWT says 039 L 8.10 kn.
    twa, tws = true_wind_from_apparent(np.radians([-22.0]), np.array([13.41 * KNOT]), np.array([6.11 * KNOT]))
    assert math.degrees(twa[0]) == pytest.approx(-38.46, abs=0.02)
    assert tws[0] / KNOT == pytest.approx(8.076, abs=0.002)


def test_true_wind_over_ground_is_the_wind_the_boat_sails_in():
    # Boat heading east at 2 m/s over ground in a 5 m/s northerly: the apparent wind comes
    # from forward of the port beam: atan2(-5, 2) off the bow.
    awa = math.atan2(-5.0, 2.0)
    twd, tws = true_wind_over_ground([awa], [math.hypot(5.0, 2.0)], [math.pi / 2], [0.0], [2.0])
    assert tws[0] == pytest.approx(5.0)
    assert twd[0] == pytest.approx(0.0, abs=1e-12) or twd[0] == pytest.approx(2 * math.pi)


def test_plaka_true_wind_comes_from_mwv_t_and_agrees_with_the_computed(plaka):
    s, _ = plaka
    assert "MWV T" in s.source
    # the first MWV T of the log: $IIMWV,313,T,08.16,N,A (second cycle, GLL time 09:55:59)
    assert math.degrees(s.twa[0]) == pytest.approx(-47.0)
    assert s.tws[0] / KNOT == pytest.approx(8.16)
    assert s.speed[0] / KNOT == pytest.approx(6.12)  # the VHW of the same cycle
    assert s.t[0] == pytest.approx(9 * 3600 + 55 * 60 + 59)
    computed = samples_from_nmea(PLAKA, "computed")
    assert "computed" in computed.source
    # same physics, different instruments: the medians agree within a few degrees / 0.5 kn
    dtwa = float(s.check.split("|dTWA| ")[1].split(" deg")[0])
    dtws = float(s.check.split("|dTWS| ")[1].split(" kn")[0])
    assert dtwa < 6.0 and dtws < 0.5


def test_plaka_is_judged_mostly_motoring_with_reasons(plaka):
    _, v = plaka
    assert v.share["motoring"] > 0.85
    assert set(v.reasons) >= {"no-go", "faster than the wind", "engine speed"}
    seg = {g.t0: g for g in v.segments}
    # 09:56-09:57: 6.1 kn at 28 deg TWA in 8.3 kn -> inside the no-go zone
    g = seg[35820.0]
    assert g.verdict == "motoring" and g.reason.startswith("no-go")
    # 6 kn or more in less than 4 kn of wind: nowhere a sailing boat
    fast = [g for g in v.segments if g.speed > 5.8 * KNOT and g.tws < 4.0 * KNOT]
    assert len(fast) >= 10
    assert all(g.verdict == "motoring" for g in fast)


def test_no_motoring_sample_reaches_the_polar(plaka):
    s, v = plaka
    mask = sample_mask(len(s), v.segments, "sailing")
    for g in v.segments:
        if g.verdict != "sailing":
            assert not mask[g.i0 : g.i1].any()
    p = bin_polar(s, mask, min_samples=1)
    assert p.count.sum() == mask.sum() - np.sum(mask & (s.tws / KNOT < 1.0))  # below the first TWS bin
    # with the default 10 readings per cell the log gives no polar at all
    assert bin_polar(s, mask).filled.sum() == 0


def _seg(t0: float, speed_kn: float, tws_kn: float, twa_deg: float) -> Segment:
    return Segment(0, 0, t0, t0 + 58.0, speed_kn * KNOT, 0.05, tws_kn * KNOT, math.radians(twa_deg))


def test_a_boat_whose_speed_follows_the_wind_is_sailing_and_a_constant_one_is_not():
    sailing = [_seg(60.0 * i, 0.5 * w, w, 90.0) for i, w in enumerate((6, 7, 8, 9, 10, 11, 12))]
    assert [g.verdict for g in classify(sailing)] == ["sailing"] * 7
    engine = [_seg(60.0 * i, 5.0, w, 90.0) for i, w in enumerate((5, 6, 7, 8, 9, 10, 11))]
    out = classify(engine)
    assert all(g.verdict == "motoring" and g.reason.startswith("engine speed") for g in out)
    # the same constant speed in strong wind is a boat at hull speed, not an engine
    hull = [_seg(60.0 * i, 5.0, w, 90.0) for i, w in enumerate((12, 14, 16, 18, 20))]
    assert all(g.verdict == "sailing" for g in classify(hull, MotoringRule()))


def test_polar_csv_is_qtvlm_layout():
    t = np.arange(40.0)
    s = WindSamples(
        t,
        np.radians(np.r_[[90.0] * 20, [-150.0] * 20]),
        np.full(40, 6.0 * KNOT),
        np.r_[[3.0 * KNOT] * 20, [2.5 * KNOT] * 20],
        "test",
    )
    p = bin_polar(s, np.ones(40, bool), min_samples=10)
    lines = polar_csv(p).splitlines()
    assert lines[0] == "TWA\\TWS;2;4;6"
    assert lines[1].split(";") == ["0", "", "", ""]
    assert lines[1 + 9] == "90;;;3.00" and lines[1 + 15] == "150;;;2.50"
    assert len(lines) == 1 + 19


def test_cli_refuses_plaka_and_says_why(tmp_path):
    out = tmp_path / "p.csv"
    r = subprocess.run(
        [sys.executable, "-m", "avalon_tools.cli", "polar", "--from-log", str(PLAKA), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 1, r.stderr
    assert "motoring 9" in r.stdout and "no-go" in r.stdout
    assert "refused" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()
