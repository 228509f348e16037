"""Campaign files -> runs -> scenarios -> result rows (no cluster here)."""

from __future__ import annotations

import math

import pytest

from avalon_sim.core.scenario import load_scenario
from avalon_tools.core import campaign as cp

SPEC = {
    "name": "t",
    "seed": 3,
    "families": [
        {
            "name": "legs",
            "runs": 4,
            "grid": {"twa_deg": [0, 90]},
            "params": {
                "wind_kn": {"uniform": [4, 25]},
                "ships": {"integers": [0, 5]},
                "fault": {"choice": ["none", "gps_freeze", "rudder_blocked", "imu_freeze"]},
                "leg_m": 60.0,
            },
        }
    ],
}


def test_runs_depend_only_on_the_campaign_seed_and_their_index():
    a = cp.expand(cp.parse_campaign(SPEC))
    b = cp.expand(cp.parse_campaign(SPEC))
    assert [s.run_id for s in a] == [f"legs/{g:03d}/{r:05d}" for g in range(2) for r in range(4)]
    assert a == b
    assert len({s.seed for s in a}) == len(a)
    assert {s.params["twa_deg"] for s in a} == {0.0, 90.0}
    assert all(4.0 <= s.params["wind_kn"] <= 25.0 and 0 <= s.params["ships"] <= 5 for s in a)
    # one more family changes nothing of the first one's runs
    more = {**SPEC, "families": [*SPEC["families"], {"name": "x", "runs": 2}]}
    assert cp.expand(cp.parse_campaign(more))[: len(a)] == a
    other = cp.expand(cp.parse_campaign({**SPEC, "seed": 4}))
    assert [s.seed for s in other] != [s.seed for s in a]


@pytest.mark.parametrize(
    ("families", "message"),
    [
        ([{"name": "a", "params": {"wind": 3}}], "unknown parameter 'wind'"),
        ([{"name": "a", "params": {"wind_kn": {"normal": [1, 2]}}}], "uniform/integers/choice"),
        ([{"name": "a", "params": {"fault": {"choice": ["gps_melt"]}}}], "unknown fault 'gps_melt'"),
        ([{"name": "a", "runs": 0}], "runs: expected an integer >= 1"),
        ([], "'families' must be a non-empty list"),
    ],
)
def test_bad_campaigns_are_refused_in_one_line(families, message):
    with pytest.raises(cp.CampaignError) as err:
        cp.parse_campaign({"families": families})
    assert message in str(err.value) and "\n" not in str(err.value)


def test_every_run_builds_a_valid_scenario_with_its_ships_and_fault():
    for spec in cp.expand(cp.parse_campaign(SPEC)):
        data, encounters = cp.build_scenario(spec)
        sc = load_scenario(data)
        assert len(sc.traffic.ships) == len(encounters) == spec.params["ships"]
        assert set(encounters) <= set(cp.ENCOUNTERS)
        assert len(sc.faults) == (0 if spec.params["fault"] == "none" else 1)
        wp = sc.frame.to_ned(sc.route.waypoints[0].lat, sc.route.waypoints[0].lon)
        assert math.isclose(math.hypot(*wp), 60.0, rel_tol=1e-6)


def test_a_run_that_raises_is_a_row_with_its_error(monkeypatch):
    spec = cp.expand(cp.parse_campaign(SPEC))[0]

    def boom(_spec):
        raise RuntimeError("solver exploded\nsecond line")

    monkeypatch.setattr(cp, "build_scenario", boom)
    row = cp.run_one(spec)
    assert row["error"] == "RuntimeError: solver exploded"
    assert row["run_id"] == spec.run_id and math.isnan(row["time_s"])


def test_summary_counts_by_condition():
    rows = [
        {
            "error": "",
            "p_wind_kn": 5.0,
            "p_waves_m": 0.2,
            "p_fault": "none",
            "ships": 0,
            "completed": True,
            "time_ratio": 1.2,
            "collisions": 0,
            "fault_kind": "",
            "fault_target": "",
            "detect_delay_s": math.nan,
            "false_alarms": 1,
        },
        {
            "error": "",
            "p_wind_kn": 22.0,
            "p_waves_m": 2.0,
            "p_fault": "gps_freeze",
            "ships": 2,
            "completed": False,
            "time_ratio": math.nan,
            "collisions": 1,
            "fault_kind": "freeze",
            "fault_target": "gps",
            "detect_delay_s": 2.0,
            "false_alarms": 0,
        },
        {"error": "RuntimeError: x", "p_wind_kn": 10.0},
    ]
    table = {r["condition"]: r for r in cp.summarize(rows)}
    assert table["all"]["runs"] == 2 and table["raised"]["runs"] == 1
    assert table["all"]["completed"] == 0.5 and table["all"]["collisions"] == 1
    assert table["wind 20-25 kn"]["detected"] == 1.0 and table["wind 20-25 kn"]["delay_median_s"] == 2.0
    assert table["fault none"]["false_alarms_per_run"] == 1.0
    assert "| all | 2 |" in cp.format_summary(cp.summarize(rows))


def test_the_shipped_campaigns_are_valid():
    from avalon_tools.verbs.evaluate import campaign_path

    sizes = {n: len(cp.expand(cp.load_campaign(campaign_path(n)))) for n in ("quick", "robustness", "suites")}
    assert sizes == {"quick": 20, "robustness": 1000, "suites": 19}
