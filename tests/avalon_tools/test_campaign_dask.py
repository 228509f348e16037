"""Campaigns on Dask: 20 runs on a 2-worker LocalCluster with one worker killed (kill -9)
mid-campaign, resumed, and the same runs on 1 worker giving the same table; and a campaign
sent by `avalon evaluate --scheduler` to a scheduler and worker on another host (a network
namespace) giving the local table."""

from __future__ import annotations

import math
import os
import signal
import subprocess
from pathlib import Path

import psutil
import yaml

from avalon_tools.campaign_runner import read_rows, run_campaign
from avalon_tools.core.campaign import TIMING_COLUMNS, parse_campaign
from netns import spawn, two_hosts
from rosutil import ROOT, stop_group, wait_until


def _campaign_dict(runs: int) -> dict:
    return {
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


def _campaign(runs: int):
    return parse_campaign(_campaign_dict(runs))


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


SCHEDULER_IP, WORKER_IP = "10.98.0.1", "10.98.0.2"


def _in_ns(ns: str, shell: str, log: Path) -> subprocess.Popen:
    """``shell`` run by bash in namespace ``ns`` with the workspace sourced (own process group)."""
    return spawn(ns, ["bash", "-c", f"source {ROOT}/scripts/env.sh && exec {shell}"], log)


def test_campaign_on_a_scheduler_of_another_host_gives_the_local_table(tmp_path):
    """The two-machine recipe of the README on two network namespaces: `dask scheduler` on
    host a, `dask worker` only on host b, `avalon evaluate --scheduler` on host a; every run
    therefore crosses the link, and the table equals a LocalCluster's. An address with no
    scheduler behind it is one error line."""
    camp_file = tmp_path / "ci.yaml"
    camp_file.write_text(yaml.safe_dump(_campaign_dict(6)))
    address = f"tcp://{SCHEDULER_IP}:8786"
    with two_hosts(("ca", "cb"), (f"{SCHEDULER_IP}/24", f"{WORKER_IP}/24")) as (host_a, host_b):
        sched_log, worker_log = tmp_path / "scheduler.log", tmp_path / "worker.log"
        scheduler = _in_ns(
            host_a, f"dask scheduler --host {SCHEDULER_IP} --port 8786 --no-dashboard", sched_log
        )
        worker = None
        try:
            assert wait_until(lambda: "Scheduler at:" in sched_log.read_text(), 60.0), sched_log.read_text()
            worker = _in_ns(
                host_b, f"dask worker {address} --nworkers 1 --nthreads 1 --no-dashboard", worker_log
            )
            assert wait_until(lambda: "Registered to" in worker_log.read_text(), 60.0), worker_log.read_text()
            cmd = ["ip", "netns", "exec", host_a, str(ROOT / "scripts" / "avalon"), "evaluate"]
            res = subprocess.run(
                [
                    *cmd,
                    "--campaign",
                    str(camp_file),
                    "--scheduler",
                    address,
                    "--out",
                    str(tmp_path / "remote"),
                ],
                capture_output=True,
                text=True,
                timeout=300,
            )
            assert res.returncode == 0, (
                res.stdout[-2000:] + res.stderr[-2000:] + worker_log.read_text()[-2000:]
            )
            assert f"on {address}; results in" in res.stdout
            assert "6 runs: 0 already done, 6 run now (0 raised)" in res.stdout, res.stdout

            # nothing listens on host b's port: Dask's connect timeout, then one line
            env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "3s"}
            bad = subprocess.run(
                [*cmd, "--campaign", str(camp_file), "--scheduler", f"tcp://{WORKER_IP}:8786"],
                capture_output=True,
                text=True,
                timeout=120,
                env=env,
            )
            assert bad.returncode != 0
            err = bad.stderr.strip().splitlines()
            assert len(err) == 1 and err[0].startswith(
                f"avalon evaluate: error: cannot reach the Dask scheduler tcp://{WORKER_IP}:8786"
            ), bad.stderr
        finally:
            for proc in (worker, scheduler):
                if proc is not None:
                    stop_group(proc)
    remote = read_rows(tmp_path / "remote")
    local = run_campaign(_campaign(6), tmp_path / "local", workers=1, progress=None).rows
    assert (
        [r["run_id"] for r in remote]
        == [r["run_id"] for r in local]
        == [f"tiny/000/{i:05d}" for i in range(6)]
    )
    for a, b in zip(remote, local, strict=True):
        assert _same(a, b), (a["run_id"], {k: (a[k], b[k]) for k in a if a[k] != b[k]})
