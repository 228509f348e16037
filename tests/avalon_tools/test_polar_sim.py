"""Measured polar where the truth is known: simulator bags (sensor noise) written with the
simulator node's conversions and the project's bag writer, read back by `avalon polar`."""

from __future__ import annotations

import subprocess
import sys

import pytest

from avalon_common.core.model import load_params
from avalon_common.core.polar import load_polar
from avalon_tools.core.simruns import motoring_sweep, polar_sweep
from avalon_tools.simbag import write_sim_bag

KNOT = 1852.0 / 3600.0
CLI = [sys.executable, "-m", "avalon_tools.cli", "polar", "--from-log"]


@pytest.fixture(scope="module")
def boat():
    p = load_params()
    return p, load_polar(p)


def test_a_sailing_sweep_gives_back_the_model_polar(boat, tmp_path):
    params, polar = boat
    records = polar_sweep(
        params, polar, [6 * KNOT, 10 * KNOT], (70, 110, 150), hold_s=90.0, physics_dt_s=0.05
    )
    write_sim_bag(tmp_path / "sail", records)
    out = tmp_path / "p.csv"
    r = subprocess.run(
        [*CLI, str(tmp_path / "sail"), "-o", str(out), "--plot", str(tmp_path / "p.png")],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr
    assert "sailing 100%" in r.stdout
    err = float(r.stdout.split("median |measured - model| ")[1].split(" kn")[0])
    assert err <= 0.2
    rows = [line.split(";") for line in out.read_text().splitlines()]
    assert rows[0][:4] == ["TWA\\TWS", "2", "4", "6"]
    filled = [(row[0], j) for row in rows[1:] for j, c in enumerate(row[1:]) if c]
    assert len(filled) >= 4 and (tmp_path / "p.png").stat().st_size > 0


def test_a_motoring_sweep_is_refused(boat, tmp_path):
    params, _ = boat
    records = motoring_sweep(
        params,
        150.0,
        [6 * KNOT, 10 * KNOT, 14 * KNOT],
        (10, 70, 110, 150, 180),
        hold_s=90.0,
        physics_dt_s=0.05,
    )
    write_sim_bag(tmp_path / "motor", records)
    out = tmp_path / "m.csv"
    r = subprocess.run(
        [*CLI, str(tmp_path / "motor"), "-o", str(out)], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 1, r.stdout + r.stderr
    assert "sailing 0%" in r.stdout and "refused" in r.stderr and not out.exists()
