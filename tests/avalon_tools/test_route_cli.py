"""`avalon route` on the real GFS forecast: a route round the Cotentin that keeps off land."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from avalon_nav.core.landmask import LandMask
from avalon_tools import cli
from datafiles import DATA

GFS = DATA / "grib" / "gfs-2011-01-10-t12z-120h-10m-wind-2p5deg.grib2"
# from the Baie de Seine to the west coast of the Cotentin: the direct line crosses it
ARGS = ["route", "--grib", str(GFS), "--from", "49.55,-1.10", "--to", "49.45,-1.95"]
START = ["--start", "2011-01-15T12:00Z"]


def test_route_on_real_gfs_keeps_off_land(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    chart = tmp_path / "route.png"
    assert cli.main([*ARGS, *START, "--persist", "--json", "-o", str(chart)]) == 0
    out = json.loads(capsys.readouterr().out)
    wps = out["waypoints"]
    assert wps[0]["lat_deg"] == 49.55 and wps[-1]["lon_deg"] == -1.95
    assert out["eta_s"] == wps[-1]["eta_s"] > 0.0
    assert all(b["eta_s"] > a["eta_s"] for a, b in zip(wps, wps[1:], strict=False))
    la = np.array([w["lat_deg"] for w in wps])
    lo = np.array([w["lon_deg"] for w in wps])
    assert la.max() > 49.70  # round Cap de la Hague (49.72 N), not across the peninsula
    # every leg, sampled every 1/50, at least the clearance (500 m) from land
    land = LandMask.for_box(49.0, 50.2, -2.6, -0.5)
    f = np.linspace(0.0, 1.0, 51)[None, :]
    d = land.distance(la[:-1, None] + f * np.diff(la)[:, None], lo[:-1, None] + f * np.diff(lo)[:, None])
    assert d.min() > 500.0
    assert chart.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_route_text_says_persisted(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([*ARGS, *START, "--persist", "--no-land", "--step-min", "30"]) == 0
    text = capsys.readouterr().out
    assert "held constant in time (persist)" in text
    assert "ETA 2011-01-15T" in text and "land ignored" in text


def test_route_errors_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main([*ARGS, *START]) == 2  # a single step without --persist
    err = capsys.readouterr().err.strip()
    assert err.startswith("avalon route: error:") and "persist" in err and "\n" not in err
    on_land = [
        "route",
        "--grib",
        str(GFS),
        "--from",
        "49.40,-1.40",
        "--to",
        "49.45,-1.95",
        *START,
        "--persist",
    ]
    assert cli.main(on_land) == 2
    assert "on land" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["route", "--grib", str(GFS), "--from", "north", "--to", "1,2", *START])


def _model_polar_csv(path: Path) -> None:
    """The model's polar written as `avalon polar --from-log` writes a measured one."""
    from avalon_common.core.model import BoatParams
    from avalon_common.core.polar import KNOT_MPS, load_polar
    from avalon_tools.core.polar_log import BinnedPolar, polar_csv

    p = load_polar(BoatParams())
    kn = p.speeds.T / KNOT_MPS
    ones = np.ones(kn.shape, dtype=int)
    path.write_text(
        polar_csv(BinnedPolar(np.degrees(p.twa_grid), p.tws_grid / KNOT_MPS, kn, kn, kn, ones, 1))
    )


def test_route_with_the_model_polar_as_csv_is_the_same_route(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    csv = tmp_path / "polar.csv"
    _model_polar_csv(csv)
    common = [*ARGS, *START, "--persist", "--no-land", "--step-min", "30", "--json"]
    assert cli.main(common) == 0
    model = json.loads(capsys.readouterr().out)
    assert cli.main([*common, "--polar", str(csv)]) == 0
    table = json.loads(capsys.readouterr().out)
    # the CSV holds the speeds to 0.01 kn (0.1-0.5 % of them): the same ETA to 0.5 %, the same legs
    assert table["eta_s"] == pytest.approx(model["eta_s"], rel=5e-3)
    assert len(table["waypoints"]) == len(model["waypoints"])
    for a, b in zip(model["waypoints"], table["waypoints"], strict=True):
        assert a["lat_deg"] == pytest.approx(b["lat_deg"], abs=2e-3)
        assert a["lon_deg"] == pytest.approx(b["lon_deg"], abs=2e-3)


def test_route_refuses_a_bad_polar_file_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("TWA\\TWS;6;12\n0;0;0\n90;4\n")
    assert cli.main([*ARGS, *START, "--persist", "--no-land", "--polar", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("avalon route: error:") and "bad.csv line 3" in err and "\n" not in err
