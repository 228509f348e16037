"""System identification report: plots per signal, residual histograms, the table."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .sysid import FitResult, Grid, simulate_segment  # noqa: E402

_SIGNALS = (
    ("heading", "heading (deg)", True),
    ("yaw_rate", "yaw rate (deg/s)", True),
    ("u", "surge u (m/s)", False),
    ("v", "sway v (m/s)", False),
)


def _held_out_series(res: FitResult, g: Grid, dt: float) -> dict[str, np.ndarray]:
    """Measured, start-predicted and fitted-predicted signals over the held-out segments,
    joined (NaN between segments so the lines break)."""
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("t", "meas", "start", "fit")}
    for i0, i1 in res.held_out:
        meas = np.column_stack([g.heading[i0:i1], g.yaw_rate[i0:i1], g.u[i0:i1], g.v[i0:i1]])
        for key, arr in (
            ("meas", meas),
            ("start", simulate_segment(res.start_params, g, i0, i1, dt)),
            ("fit", simulate_segment(res.params, g, i0, i1, dt)),
        ):
            cols[key].append(np.vstack([arr, np.full((1, 4), np.nan)]))
        cols["t"].append(np.r_[g.t[i0:i1], np.nan])
    return {k: np.concatenate(v) for k, v in cols.items()}


def write_report(res: FitResult, g: Grid, dt: float, out_dir: Path, title: str = "") -> list[Path]:
    """Write ``signals.png``, ``residuals.png`` and ``report.md`` into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    s = _held_out_series(res, g, dt)
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    for k, (ax, (_name, label, deg)) in enumerate(zip(axes, _SIGNALS, strict=False)):
        f = (lambda a: np.degrees(a)) if deg else (lambda a: a)
        m, p0, p1 = s["meas"][:, k], s["start"][:, k], s["fit"][:, k]
        if k == 0:  # heading: unwrap per segment is enough for a plot; show the error instead
            m, p0, p1 = np.zeros_like(m), np.angle(np.exp(1j * (p0 - m))), np.angle(np.exp(1j * (p1 - m)))
            label = "heading error (deg)"
        ax.plot(s["t"], f(m), "k-", lw=0.8, label="measured")
        ax.plot(s["t"], f(p0), "-", color="tab:red", lw=0.9, label="predicted, start parameters")
        ax.plot(s["t"], f(p1), "-", color="tab:blue", lw=0.9, label="predicted, fitted parameters")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s), held-out segments")
    fig.suptitle(title or "held-out prediction")
    fig.tight_layout()
    p_sig = out_dir / "signals.png"
    fig.savefig(p_sig, dpi=100)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, k, label in ((axes[0], 1, "yaw-rate residual (deg/s)"), (axes[1], 2, "surge residual (m/s)")):
        scale = math.degrees(1.0) if k == 1 else 1.0
        for key, colour, name in (("start", "tab:red", "start"), ("fit", "tab:blue", "fitted")):
            r = (s[key][:, k] - s["meas"][:, k]) * scale
            r = r[np.isfinite(r)]
            ax.hist(r, bins=60, alpha=0.5, color=colour, label=name)
        ax.set_xlabel(label)
        ax.legend()
    fig.tight_layout()
    p_res = out_dir / "residuals.png"
    fig.savefig(p_res, dpi=100)
    plt.close(fig)

    p_md = out_dir / "report.md"
    p_md.write_text(report_text(res))
    return [p_sig, p_res, p_md]


def report_text(res: FitResult) -> str:
    """The report as Markdown: method, table, correlation matrix, held-out errors."""
    n = len(res.names)
    corr = ["| | " + " | ".join(res.names) + " |", "|---" * (n + 1) + "|"]
    for i, name in enumerate(res.names):
        corr.append(f"| {name} | " + " | ".join(f"{res.corr[i, j]:+.2f}" for j in range(n)) + " |")
    b, a = res.before, res.after
    lines = [
        "# System identification",
        "",
        "Multiple shooting over short segments, each started from the measured state plus a "
        "fitted yaw-rate, surge and sway offset; scipy.optimize.least_squares, soft-L1 loss, "
        f"log-scale bounds (x/÷ 4 around the start). {len(res.fit_segments)} segments fitted, "
        f"{len(res.held_out)} held out (predicted from the measured state); {res.nfev} "
        f"evaluations: {res.message}",
        "",
        f"The predictor carries the {res.waves_text()}." if res.waves.present else f"{res.waves_text()}.",
        "",
        res.table(),
        "",
        "Not identifiable = relative standard error above 10 % or correlation above 0.98 with "
        "another parameter: such a value is only as good as the start. The standard errors "
        "assume independent residuals and are optimistic when the residuals are correlated in "
        "time (gusts, the sea's unmodelled structure): the simulator round trip shows biases of a "
        "few per cent.",
        "",
        "## Correlation",
        "",
        *corr,
        "",
        "## Held-out prediction (RMS)",
        "",
        "| | start | fitted | fitted / start |",
        "|---|---|---|---|",
        f"| yaw rate (deg/s) | {math.degrees(b.yaw_rate_rms):.3f} | {math.degrees(a.yaw_rate_rms):.3f} | "
        f"{a.yaw_rate_rms / b.yaw_rate_rms:.2f} |",
        f"| speed (m/s) | {b.speed_rms:.3f} | {a.speed_rms:.3f} | {a.speed_rms / b.speed_rms:.2f} |",
        "",
        "Plots: signals.png (measured, predicted with the start and the fitted parameters), residuals.png.",
        "",
    ]
    return "\n".join(lines)
