"""Tests of the qtVlm polar table reader (avalon_common.core.polar.read_polar_csv)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avalon_common.core.model import BoatParams
from avalon_common.core.polar import KNOT_MPS, PolarError, load_polar, read_polar_csv

TABLE = "TWA\\TWS;6;12\n0;0;0\n45;3;4\n90;4;5.5\n135;;5\n180;2.5;4\n"


@pytest.fixture(scope="module")
def model():
    return load_polar(BoatParams())


def test_reads_the_table_in_si_units(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text(TABLE)
    p = read_polar_csv(f)
    assert p.speed(math.radians(90.0), 6 * KNOT_MPS) == pytest.approx(4 * KNOT_MPS)
    assert p.speed(math.radians(-45.0), 12 * KNOT_MPS) == pytest.approx(4 * KNOT_MPS)  # either side
    # halfway between cells: bilinear
    assert p.speed(math.radians(67.5), 9 * KNOT_MPS) == pytest.approx(np.mean([3, 4, 4, 5.5]) * KNOT_MPS)
    # the empty cell without a fallback is 0: never routed through
    assert p.speed(math.radians(135.0), 6 * KNOT_MPS) == 0.0
    assert np.all(np.isnan(p.sails))


def test_empty_cells_take_the_fallback_scaled_by_the_measured_ratio(tmp_path, model):
    tws_kn = np.array([6.0, 12.0])
    twa_deg = np.arange(0.0, 181.0, 15.0)
    kn = model.speed_array(np.radians(twa_deg)[:, None], tws_kn[None, :] * KNOT_MPS) / KNOT_MPS
    rows = ["TWA\\TWS;6;12"]
    for i, a in enumerate(twa_deg):
        cells = ["" if (i == 6 and j == 0) else f"{0.8 * kn[i, j]:.4f}" for j in range(2)]
        rows.append(f"{a:g};" + ";".join(cells))
    f = tmp_path / "m.csv"
    f.write_text("\n".join(rows) + "\n")
    p = read_polar_csv(f, fallback=model)
    assert p.speed(math.radians(90.0), 6 * KNOT_MPS) == pytest.approx(0.8 * kn[6, 0] * KNOT_MPS, rel=1e-3)


def test_a_table_short_of_0_and_180_is_closed(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("TWA\\TWS;10\n40;3\n150;4\n")
    p = read_polar_csv(f)
    assert p.speed(0.0, 10 * KNOT_MPS) == 0.0
    assert p.speed(math.pi, 10 * KNOT_MPS) == pytest.approx(4 * KNOT_MPS)


@pytest.mark.parametrize(
    "text, problem",
    [
        ("", "empty"),
        ("TWA,TWS,6\n0,0\n", "semicolon"),
        ("TWS;6;12\n0;0;0\n90;4;5\n", "first cell"),
        ("TWA\\TWS;6;x\n0;0;0\n90;4;5\n", "wind speed 'x'"),
        ("TWA\\TWS;12;6\n0;0;0\n90;4;5\n", "ascending"),
        ("TWA\\TWS;6;12\n0;0;0\n90;4\n", "2 cells"),
        ("TWA\\TWS;6;12\n0;0;0\n90;4;fast\n", "boat speed 'fast'"),
        ("TWA\\TWS;6;12\n90;0;0\n45;4;5\n", "wind angles"),
        ("TWA\\TWS;6;12\n0;0;0\n200;4;5\n", "wind angles"),
        ("TWA\\TWS;6;12\n0;0;0\n90;-4;5\n", "negative"),
        ("TWA\\TWS;6;12\n0;;\n90;;\n", "no boat speed"),
    ],
)
def test_malformed_files_are_refused_with_one_line(tmp_path, text, problem):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(PolarError) as exc:
        read_polar_csv(f)
    msg = str(exc.value)
    assert problem in msg and "\n" not in msg and "bad.csv" in msg


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(PolarError, match="cannot read"):
        read_polar_csv(tmp_path / "none.csv")
