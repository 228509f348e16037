"""Campaigns on a Dask LocalCluster: 20 runs on 2 workers with one worker killed (kill -9)
mid-campaign, resumed, and the same runs on 1 worker giving the same table."""

from __future__ import annotations

import math
import os
import signal

import psutil

from avalon_tools.campaign_runner import read_rows, run_campaign
from avalon_tools.core.campaign import TIMING_COLUMNS, parse_campaign


def _campaign(runs: int):
    return parse_campaign(
        {
            "name": "ci",
            "seed": 5,
            "families": [
                {
                    "name": "tiny",
                    "runs": runs,
                    "params": {
                        "leg_m": 40.0,
                        "twa_deg": {"uniform": [60, 120]},
                        "wind_kn": {"uniform": [8, 20]},
                        "waves_m": {"uniform": [0, 1.5]},
                        "ships": {"integers": [0, 1]},
                        "fault": {"choice": ["none", "gps_freeze", "rudder_blocked"]},
                        "fault_time_s": {"uniform": [2, 8]},
                        "max_duration_s": 45.0,
                    },
                }
            ],
        }
    )


def _workers() -> list[psutil.Process]:
    """The LocalCluster's worker processes (its nannies run in this process and spawn them)."""
    return [p for p in psutil.Process().children() if "spawn_main" in " ".join(p.cmdline())]


def _same(a: dict, b: dict) -> bool:
    for k in a:
        if k in TIMING_COLUMNS:
            continue
        x, y = a[k], b[k]
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            return False
    return True


def test_campaign_on_two_workers_survives_a_killed_worker_resumes_and_matches_one_worker(tmp_path):
    killed: list[int] = []

    def kill_one(_row: dict) -> None:
        if not killed:
            victims = _workers()
            assert victims, "no worker process found"
            os.kill(victims[0].pid, signal.SIGKILL)
            killed.append(victims[0].pid)

    rep = run_campaign(
        _campaign(20), tmp_path / "two", workers=2, progress=None, flush_every=4, on_row=kill_one
    )
    assert killed
    assert rep.total == rep.ran == 20 and rep.failed == 0, [r["error"] for r in rep.rows if r["error"]]
    rows = read_rows(tmp_path / "two")
    assert [r["run_id"] for r in rows] == [f"tiny/000/{i:05d}" for i in range(20)]
    assert all(r["sim_s"] > 0 for r in rows)
    assert any(r["fault_kind"] for r in rows) and any(r["ships"] for r in rows)

    # the runs' own span (submission to last result) sits inside the call's wall time
    assert 0.0 < rep.runs_wall_s < rep.wall_s

    again = run_campaign(_campaign(20), tmp_path / "two", workers=2, progress=None)
    assert again.skipped == 20 and again.ran == 0
    assert math.isnan(again.runs_wall_s)  # nothing submitted

    one = run_campaign(_campaign(6), tmp_path / "one", workers=1, progress=None)
    assert one.ran == 6
    for a, b in zip(read_rows(tmp_path / "one"), rows[:6], strict=False):
        assert _same(a, b), (a["run_id"], {k: (a[k], b[k]) for k in a if a[k] != b[k]})
