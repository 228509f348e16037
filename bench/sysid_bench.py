"""The boat's own model from its own logs: the measured polar where the truth is known,
and system identification. Run: `scripts/avalon bench polar.from_log_error_kn` (or a
`sysid.*` name) or `.venv/bin/python -m bench.sysid_bench` from the repo root."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from bench.registry import benchmark

KNOT = 1852.0 / 3600.0


def polar_round_trip(
    tws_kn: tuple[float, ...] = (6.0, 10.0, 14.0), hold_s: float = 150.0
) -> dict[str, float]:
    """Simulated boat (default parameters, sensor noise) sails a sweep of true wind angles
    60-180 deg on alternating tacks in each wind speed; the bag goes through the measured-
    polar pipeline. Returns the median |measured - model| (kn) over the filled cells, the
    cells filled and the sailing share; a motoring bag (sail eased, 150 N thrust) of the same
    sweep must leave no sailing data."""
    import numpy as np

    from avalon_common.core.model import load_params
    from avalon_common.core.polar import load_polar
    from avalon_tools.core.boatlog import read_boat_log
    from avalon_tools.core.polar_log import bin_polar, judge, model_error_kn, sample_mask, samples_from_series
    from avalon_tools.core.simruns import motoring_sweep, polar_sweep
    from avalon_tools.simbag import write_sim_bag

    params = load_params()
    polar = load_polar(params)
    tws = [k * KNOT for k in tws_kn]
    angles = (60, 75, 90, 105, 120, 135, 150, 165, 180)
    tmp = Path(tempfile.mkdtemp(prefix="avalon-polar-bench-"))
    out: dict[str, float] = {}
    try:
        for name, records in (
            ("sail", polar_sweep(params, polar, tws, angles, hold_s)),
            ("motor", motoring_sweep(params, 150.0, tws, (10,) + angles, hold_s)),
        ):
            write_sim_bag(tmp / name, records)
            lg = read_boat_log(tmp / name)
            assert lg.wind is not None and lg.imu is not None and lg.vel is not None
            s = samples_from_series(
                lg.wind.t,
                lg.wind["angle"],
                lg.wind["speed"],
                lg.imu.t,
                lg.imu["heading"],
                lg.vel.t,
                lg.vel["vel_north"],
                lg.vel["vel_east"],
            )
            v = judge(s)
            mask = sample_mask(len(s), v.segments, "sailing")
            model = np.array([polar.speed(a, w) for a, w in zip(s.twa, s.tws, strict=False)])
            p = bin_polar(s, mask, model_speed=model)
            out[f"{name}_error_kn"] = model_error_kn(p)
            out[f"{name}_cells"] = float(p.filled.sum())
            out[f"{name}_sailing_share"] = v.share["sailing"]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


@benchmark("polar.from_log_error_kn", unit="kn", goal="<= 0.2 (and the motoring bag refused)")
def from_log_error_kn() -> float:
    """Median |measured - model| boat speed over the filled cells of the polar measured from
    a simulated sweep bag; NaN (a failure) if the motoring bag of the same sweep left any
    filled cell."""
    r = polar_round_trip()
    return r["sail_error_kn"] if r["motor_cells"] == 0 else float("nan")


if __name__ == "__main__":
    for k, v in polar_round_trip().items():
        print(f"{k} {v:.3f}")
