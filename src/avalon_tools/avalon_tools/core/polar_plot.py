"""The measured polar drawn over the model's (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import cast

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.projections.polar import PolarAxes  # noqa: E402

from avalon_common.core.polar import Polar  # noqa: E402

from .plotting import check_output  # noqa: E402
from .polar_log import KNOT, BinnedPolar  # noqa: E402


def plot_measured_polar(measured: BinnedPolar, model: Polar | None, path: Path, title: str = "") -> Path:
    """Half-polar diagram: per true wind speed with filled cells, the measured median boat
    speed (markers, 10-90 % bars) and the model's polar at that wind speed (line)."""
    check_output(path)
    fig = plt.figure(figsize=(7.5, 7.5))
    ax = cast(PolarAxes, fig.add_subplot(projection="polar"))
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetamin(0)
    ax.set_thetamax(180)
    cols = [j for j in range(len(measured.tws_kn)) if np.any(measured.filled[:, j])]
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(cols), 1)))
    angles = np.linspace(0.0, math.pi, 181)
    for c, j in zip(colours, cols, strict=False):
        tws_kn = float(measured.tws_kn[j])
        rows = measured.filled[:, j]
        th = np.radians(measured.twa_deg[rows])
        med = measured.median_kn[rows, j]
        err = np.vstack([med - measured.p10_kn[rows, j], measured.p90_kn[rows, j] - med])
        ax.errorbar(th, med, yerr=err, fmt="o", color=c, ms=5, capsize=2, label=f"{tws_kn:g} kn measured")
        if model is not None:
            sp = model.speeds_at(tws_kn * KNOT, angles) / KNOT
            ax.plot(angles, sp, "-", color=c, lw=1.2, alpha=0.8, label=f"{tws_kn:g} kn model")
    ax.set_xlabel("boat speed (kn) against true wind angle")
    ax.set_title(title or "measured polar (markers) over the model's (lines)")
    if cols:
        ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.12), fontsize=8, ncol=2)
    else:
        ax.text(0.5, 0.5, "no sailing data", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
