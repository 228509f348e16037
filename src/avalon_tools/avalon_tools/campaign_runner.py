"""Run a campaign (:mod:`avalon_tools.core.campaign`) on Dask distributed and keep its table.

The runs go to a ``distributed`` cluster: a ``LocalCluster`` of ``workers`` single-threaded
processes by default, or an existing scheduler (``tcp://host:8786``). Every finished row is
appended at once to ``results.parts/`` (one small Parquet file per flush), so a killed
campaign loses only the runs in flight; ``results.parquet`` is the merged table, sorted by
run id. A rerun skips every run already in the table. A worker killed mid-run
(``kill -9``) makes the scheduler hand its runs to another worker; a run that raises is a
row with its ``error``.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from .core.campaign import (
    COLUMNS,
    Campaign,
    RunSpec,
    encounter_table,
    expand,
    format_encounters,
    format_summary,
    run_one,
    summarize,
)

RESULTS = "results.parquet"
PARTS = "results.parts"


@dataclass
class CampaignReport:
    """What a campaign call did: runs in the campaign, skipped (already in the table), run
    now, failed (raised, or lost), wall seconds, the table's path, all its rows, the runs
    lost with their workers too often (not in the table: the next call runs them), and the
    wall seconds from the first submission to the last result (the cluster's start-up and
    shutdown left out: the runs' own throughput)."""

    total: int
    skipped: int
    ran: int
    failed: int
    wall_s: float
    results: Path
    rows: list[dict[str, Any]]
    lost: list[str]
    runs_wall_s: float = math.nan


def read_rows(out_dir: Path) -> list[dict[str, Any]]:
    """Every row recorded so far (merged table and parts), one per run id."""
    import pyarrow.parquet as pq

    rows: dict[str, dict[str, Any]] = {}
    files = [out_dir / RESULTS] if (out_dir / RESULTS).is_file() else []
    files += sorted((out_dir / PARTS).glob("*.parquet")) if (out_dir / PARTS).is_dir() else []
    for f in files:
        try:
            table = pq.read_table(f)
        except Exception:  # noqa: BLE001 - a part cut short by a kill: its runs are simply redone
            continue
        for r in table.to_pylist():
            rows[r["run_id"]] = r
    return [rows[k] for k in sorted(rows)]


def _write(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    names = list(COLUMNS) + sorted({k for r in rows for k in r} - set(COLUMNS))
    table = pa.Table.from_pylist([{k: r.get(k) for k in names} for r in rows])
    tmp = path.with_suffix(".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)  # never a half-written table under the real name


class Progress:
    """One status line: runs done of total, failures, rate and ETA."""

    def __init__(self, total: int, out: TextIO | None) -> None:
        self.total, self.out = total, out
        self.done = self.failed = 0
        self.t0 = time.monotonic()
        self._shown = -math.inf

    def update(self, failed: bool, force: bool = False) -> None:
        self.done += 1
        self.failed += int(failed)
        now = time.monotonic()
        if self.out is None or (now - self._shown < 0.5 and not force and self.done < self.total):
            return
        self._shown = now
        el = now - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else math.nan
        width = 30
        fill = int(width * self.done / max(1, self.total))
        self.out.write(
            f"\r[{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total} runs, "
            f"{self.failed} failed, {60.0 * self.done / max(el, 1e-9):.1f}/min, ETA {_hms(eta)}   "
        )
        if self.done >= self.total:
            self.out.write("\n")
        self.out.flush()


def _hms(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


# A local cluster's housekeeping, cut down: on a 2-core machine the scheduler, the client and
# the workers' own monitors share the cores with the runs. Measured (8 runs of 60 m legs, 1
# worker, CPU seconds of the whole process tree, load 13-14): 12.8 and 10.3 s with the
# defaults, 9.8 and 7.3 s with these and no dashboard.
QUIET_CLUSTER = {
    "distributed.worker.profile.enabled": False,  # a stack sample of the run every 10 ms
    "distributed.admin.system-monitor.interval": "5s",  # psutil CPU/memory/disk, was 0.5 s
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.tick.interval": "500ms",  # event-loop health check, was 20 ms
    "distributed.worker.memory.monitor-interval": "1s",  # was 100 ms
}


def _client(workers: int | None, scheduler: str | None) -> Any:
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        # Dask's own connect timeout (30 s; DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s, or
        # the user's dask config, changes it)
        return Client(scheduler, timeout=dask.config.get("distributed.comm.timeouts.connect"))
    n = workers or os.cpu_count() or 1
    # processes, one thread each: a run is pure Python (the GIL would serialise threads); the
    # nannies hand the configuration to the worker processes they start
    with dask.config.set(QUIET_CLUSTER):
        # no dashboard; the scheduler's small HTTP server (health, metrics) on a free port, so
        # two campaigns on one machine do not both ask for 8787
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": ":0"},
            silence_logs=40,
        )
        return Client(cluster)


def run_campaign(
    campaign: Campaign,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: TextIO | None = sys.stderr,
    flush_every: int = 8,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> CampaignReport:
    """Run every run of ``campaign`` not yet in ``out_dir``'s table; returns the report."""
    from distributed import as_completed

    out = Path(out_dir)
    (out / PARTS).mkdir(parents=True, exist_ok=True)
    specs = expand(campaign)
    have = {r["run_id"] for r in read_rows(out)}
    todo: list[RunSpec] = [s for s in specs if s.run_id not in have]
    # submitted in a seeded shuffled order: a campaign stopped early has a fair sample of
    # every family and grid point (a row does not depend on the order)
    order = np.random.default_rng([campaign.seed, 7]).permutation(len(todo))
    todo = [todo[i] for i in order]
    t0 = time.monotonic()
    bar = Progress(len(todo), progress)
    failed = 0
    lost: list[str] = []
    runs_wall_s = math.nan
    if todo:
        client = _client(workers, scheduler)
        try:
            # a task of a worker that dies is rescheduled by the scheduler (allowed-failures);
            # retries cover a run lost with a worker more than once
            keys = [f"run-{campaign.name}-{s.run_id}" for s in todo]
            by_key = dict(zip(keys, todo, strict=True))
            t_submit = time.monotonic()
            futures = client.map(run_one, todo, key=keys, retries=3)
            buf: list[dict[str, Any]] = []
            part = len(list((out / PARTS).glob("*.parquet")))
            try:
                for fut in as_completed(futures):
                    spec = by_key[fut.key]
                    try:
                        row = fut.result()
                    except Exception as exc:  # noqa: BLE001 - lost with its workers too often
                        # not the run's fault (its workers kept dying): not recorded, so the
                        # next call runs it again
                        lost.append(f"{spec.run_id}: {type(exc).__name__}: {exc}".splitlines()[0])
                        failed += 1
                        bar.update(True)
                        continue
                    failed += int(bool(row["error"]))
                    buf.append(row)
                    if on_row is not None:
                        on_row(row)
                    bar.update(bool(row["error"]))
                    if len(buf) >= flush_every:
                        _write(out / PARTS / f"part-{part:05d}.parquet", buf)
                        part, buf = part + 1, []
                    fut.release()
                runs_wall_s = time.monotonic() - t_submit
            finally:  # also on Ctrl-C: what finished is kept, a rerun does the rest
                if buf:
                    _write(out / PARTS / f"part-{part:05d}.parquet", buf)
                client.cancel(futures)
        finally:
            cluster = getattr(client, "cluster", None)
            client.close()
            if cluster is not None and not scheduler:
                cluster.close()
    rows = read_rows(out)
    _write(out / RESULTS, rows)
    for f in (out / PARTS).glob("*.parquet"):
        f.unlink()
    return CampaignReport(
        len(specs),
        len(specs) - len(todo),
        len(todo),
        failed,
        time.monotonic() - t0,
        out / RESULTS,
        rows,
        lost,
        runs_wall_s,
    )


def write_summary(rows: Sequence[dict[str, Any]], out_dir: str | Path) -> str:
    """Write ``summary.md`` (the condition table, then the encounter table) and
    ``summary.png`` (completion and time ratio against wind speed and sea state, CPA per
    encounter type, detection delay per fault) next to the table; returns the Markdown."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = Path(out_dir)
    text = format_summary(summarize(rows)) + "\n\n" + format_encounters(encounter_table(rows))
    (out / "summary.md").write_text(text + "\n")
    ok = [r for r in rows if not r.get("error")]
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    for col, (key, label, edges) in enumerate(
        (
            ("p_wind_kn", "true wind, kn", np.arange(4, 27, 3)),
            ("p_waves_m", "wave height, m", np.arange(0, 2.75, 0.5)),
        )
    ):
        v = np.array([float(r[key]) for r in ok])
        done = np.array([bool(r["completed"]) for r in ok])
        ratio = np.array([float(r["time_ratio"]) for r in ok])
        idx = np.digitize(v, edges)
        mids = [(edges[i - 1] + edges[i]) / 2 for i in range(1, len(edges))]
        rate = [done[idx == i].mean() if (idx == i).any() else np.nan for i in range(1, len(edges))]
        ax[0][col].plot(mids, rate, "o-")
        ax[0][col].set(xlabel=label, ylabel="completed", ylim=(0, 1.05))
        ax[1][col].scatter(v, ratio, s=6)
        ax[1][col].set(xlabel=label, ylabel="time / polar estimate")
    encs: dict[str, list[float]] = {}
    for r in ok:
        for k in range(5):
            e = r.get(f"encounter_ship{k}")
            if e:
                encs.setdefault(e, []).append(float(r[f"cpa_ship{k}_m"]))
    if encs:
        ax[0][2].boxplot(list(encs.values()), tick_labels=list(encs))
        ax[0][2].set(ylabel="min CPA, m", yscale="log")
        ax[0][2].tick_params(axis="x", rotation=20)
    delays: dict[str, list[float]] = {}
    for r in ok:
        if r["fault_kind"] and math.isfinite(float(r["detect_delay_s"])):
            delays.setdefault(f"{r['fault_kind']} {r['fault_target']}", []).append(float(r["detect_delay_s"]))
    if delays:
        ax[1][2].boxplot(list(delays.values()), tick_labels=list(delays))
        ax[1][2].set(ylabel="detection delay, s")
        plt.setp(ax[1][2].get_xticklabels(), rotation=35, ha="right")  # long fault names
    fig.tight_layout()
    fig.savefig(out / "summary.png", dpi=90)
    plt.close(fig)
    return text
