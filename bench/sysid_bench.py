"""The boat's own model from its own logs: the measured polar where the truth is known,
and system identification. Run: `scripts/avalon bench polar.from_log_error_kn` (or a
`sysid.*` name) or `.venv/bin/python -m bench.sysid_bench` from the repo root."""

from __future__ import annotations

import functools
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


N_BOATS = 10
#: The sea of the default scenario (src/avalon_sim/config/default.yaml): regular waves
WAVE_HEIGHT_M = 0.6
WAVE_PERIOD_S = 3.5
#: Boats sailed and fitted at once (separate processes; the fit is single-threaded Python)
WORKERS = 2


def _one_boat(k: int, wave_height_m: float) -> dict[str, object]:
    """Boat k of the round trip: perturbed parameters (seed 100 + k), excitation run (seed
    k), fit from the defaults, heading tracking with the default, fitted and true parameters
    in the same gusts, waves and noise."""
    from avalon_common.core.model import load_params
    from avalon_common.core.polar import load_polar
    from avalon_tools.core.boatlog import read_boat_log
    from avalon_tools.core.simruns import excitation_run, heading_tracking_rms
    from avalon_tools.core.sysid import DEFAULT_FREE, fit, perturbed, prepare
    from avalon_tools.simbag import write_sim_bag

    p0 = load_params()
    true = perturbed(p0, DEFAULT_FREE, seed=100 + k)
    tmp = Path(tempfile.mkdtemp(prefix="avalon-sysid-bench-"))
    sea = {"wave_height_m": wave_height_m, "wave_period_s": WAVE_PERIOD_S}
    try:
        bag = tmp / f"boat{k}"
        write_sim_bag(bag, excitation_run(true, load_polar(p0), 5.0, gust_std=1.0 * KNOT, seed=k, **sea))
        grid = prepare(read_boat_log(bag))
        res = fit(grid, p0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    h_def, lf_def = heading_tracking_rms(true, p0, seed=k, **sea)
    h_fit, lf_fit = heading_tracking_rms(true, res.params, seed=k, **sea)
    h_true, lf_true = heading_tracking_rms(true, true, seed=k, **sea)
    return {
        "errors": [100.0 * (v / getattr(true, n) - 1.0) for n, v in zip(res.names, res.value, strict=False)],
        "identifiable": [bool(b) for b in res.identifiable],
        "yaw": res.after.yaw_rate_rms / res.before.yaw_rate_rms,
        "head_fit": h_fit / h_def,
        "head_true": h_true / h_def,
        "head_lf_fit": lf_fit / lf_def,
        "head_lf_true": lf_true / lf_def,
        "waves": (grid.waves.height_m, grid.waves.period_s),
    }


@functools.lru_cache(maxsize=2)
def sysid_round_trip(n_boats: int = N_BOATS, wave_height_m: float = WAVE_HEIGHT_M) -> dict[str, float]:
    """Ten seeded boats, each free parameter perturbed by +-20-40 % from the defaults, sail
    the excitation run in the simulator (sensor noise, 1 kn gusts, regular waves of
    ``wave_height_m`` and 3.5 s); the bag goes through `avalon sysid`'s fit from the default
    parameters (waves estimated from the IMU pitch). Medians over the boats of: the
    parameter error (% over the identifiable parameters), held-out yaw-rate prediction RMS
    fitted / default, and the sailor's heading-tracking RMS in the same sea with the
    identified / default and true / default parameters."""
    from concurrent.futures import ProcessPoolExecutor

    import numpy as np

    boats = []
    errs: list[float] = []
    with ProcessPoolExecutor(WORKERS) as pool:
        for k, b in enumerate(pool.map(_one_boat, range(n_boats), [wave_height_m] * n_boats)):
            boats.append(b)
            errs += [abs(e) for e, ok in zip(b["errors"], b["identifiable"], strict=False) if ok]  # type: ignore[call-overload]
            print(
                f"boat {k}: param errors {[round(e, 1) for e in b['errors']]} %, "  # type: ignore[attr-defined]
                f"identifiable {sum(b['identifiable'])}, waves {b['waves']}, yaw ratio {b['yaw']:.2f}, "  # type: ignore[arg-type]
                f"heading ratio fitted {b['head_fit']:.3f} true {b['head_true']:.3f}, "
                f"LF fitted {b['head_lf_fit']:.3f} true {b['head_lf_true']:.3f}",
                flush=True,
            )
    return {
        "param_error_pct": float(np.median(errs)) if errs else float("nan"),
        "param_error_p90_pct": float(np.percentile(errs, 90)) if errs else float("nan"),
        "identifiable_per_boat": float(np.median([sum(b["identifiable"]) for b in boats])),  # type: ignore[call-overload]
        "yaw_rate_pred_rms_ratio": float(np.median([b["yaw"] for b in boats])),
        "heading_rms_ratio": float(np.median([b["head_fit"] for b in boats])),
        "heading_rms_ratio_true": float(np.median([b["head_true"] for b in boats])),
        "heading_lf_rms_ratio": float(np.median([b["head_lf_fit"] for b in boats])),
        "heading_lf_rms_ratio_true": float(np.median([b["head_lf_true"] for b in boats])),
    }


@benchmark("sysid.param_error_pct", unit="%", goal="<= 5")
def param_error_pct() -> float:
    """Median |fitted / true - 1| over the identifiable parameters of ten perturbed boats."""
    return sysid_round_trip()["param_error_pct"]


@benchmark("sysid.yaw_rate_pred_rms_ratio", unit="ratio", goal="<= 0.3")
def yaw_rate_pred_rms_ratio() -> float:
    """Held-out yaw-rate prediction RMS, fitted / default parameters (median of ten boats)."""
    return sysid_round_trip()["yaw_rate_pred_rms_ratio"]


@benchmark("sysid.heading_rms_ratio", unit="ratio", goal="< 1 (true-parameter figure printed beside)")
def heading_rms_ratio() -> float:
    """Sailor heading-tracking RMS on the perturbed boat, identified / default parameters
    (median of ten boats); the true / default figure is printed."""
    r = sysid_round_trip()
    print(f"sysid.heading_rms_ratio with the true parameters: {r['heading_rms_ratio_true']:.3f}")
    return r["heading_rms_ratio"]


@benchmark("sysid.heading_lf_rms_ratio", unit="ratio", goal="< 1 (true-parameter figure printed beside)")
def heading_lf_rms_ratio() -> float:
    """As sysid.heading_rms_ratio on the low-frequency heading error (averaged over two wave
    periods): what the wave-filtered autopilot steers; the true / default figure is printed."""
    r = sysid_round_trip()
    print(f"sysid.heading_lf_rms_ratio with the true parameters: {r['heading_lf_rms_ratio_true']:.3f}")
    return r["heading_lf_rms_ratio"]


if __name__ == "__main__":
    import sys

    if "polar" in sys.argv[1:]:
        for k, v in polar_round_trip().items():
            print(f"{k} {v:.3f}")
    else:
        calm = "calm" in sys.argv[1:]  # the same round trip without waves
        for k, v in sysid_round_trip(wave_height_m=0.0 if calm else WAVE_HEIGHT_M).items():
            print(f"{k} {v:.3f}")
