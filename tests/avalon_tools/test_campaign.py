"""Campaign files -> runs -> scenarios -> result rows (no cluster here)."""

from __future__ import annotations

import math

import numpy as np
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
        ([{"name": "a", "params": {"kind": "replay"}}], "kind: expected one of stack, encounters"),
        ([{"name": "a", "params": {"course": "atlantis"}}], "no shipped scenario 'atlantis'"),
        ([{"name": "a", "grid": {"fault": ["none", "gps_melt"]}}], "unknown fault 'gps_melt'"),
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
        for ship in data["traffic"]["ships"]:
            # outside its safety radius at the start, unless already passing 0.9 along the leg
            sx, sy = cp._ship_track(ship, np.zeros(1))
            along = math.hypot(ship["passes_through"]["x_m"], ship["passes_through"]["y_m"]) / 60.0
            outside = math.hypot(sx[0], sy[0]) >= cp.safety_radius_m(ship) - 1e-6
            late = ship["passes_through"]["t_s"] >= cp.MIN_WARNING_S - 1e-6
            assert (outside and late) or along >= 0.9 - 1e-9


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
    # the second run's ships: a contact on the first (overtaken), a clear pass on the second
    rows[1].update(
        encounter_ship0="overtaking",
        cpa_ship0_m=3.0,
        contact_ship0=True,
        encounter_ship1="head_on",
        cpa_ship1_m=80.0,
        contact_ship1=False,
        collision_causes="overtaken",
    )
    enc = {r["encounter"]: r for r in cp.encounter_table(rows)}
    assert enc["overtaking"]["contacts"] == enc["overtaking"]["overtaken"] == 1
    assert enc["head_on"]["ships"] == 1 and enc["head_on"]["contacts"] == 0
    assert enc["head_on"]["cpa_median_m"] == 80.0 and enc["crossing_port"]["ships"] == 0


def test_the_shipped_campaigns_are_valid():
    from avalon_tools.verbs.evaluate import campaign_path

    sizes = {n: len(cp.expand(cp.load_campaign(campaign_path(n)))) for n in ("quick", "robustness", "suites")}
    assert sizes == {"quick": 20, "robustness": 1000, "suites": 26}


def test_a_raised_row_and_a_finished_row_share_a_parquet_table(tmp_path, monkeypatch):
    import pyarrow.parquet as pq

    from avalon_tools import campaign_runner as cr

    spec = cp.expand(cp.parse_campaign(SPEC))[0]

    def finished(row, _spec):
        row.update(completed=True, contact_ship0=False, tacks=2, collisions=0)

    monkeypatch.setattr(cp, "_fill", finished)
    ok = cp.run_one(spec)
    monkeypatch.setattr(cp, "_fill", lambda _row, _spec: 1 / 0)
    bad = cp.run_one(spec)
    assert bad["error"].startswith("ZeroDivisionError") and bad["completed"] is None
    for order in ([ok, bad], [bad, ok]):  # either one first fixes the column types
        cr._write(tmp_path / "t.parquet", order)
        table = pq.read_table(tmp_path / "t.parquet").to_pylist()
        assert [r["completed"] for r in table] == [r["completed"] for r in order]
        assert [r["contact_ship0"] for r in table] == [r["contact_ship0"] for r in order]


SHIP = {"length_m": 200.0, "beam_m": 200.0 / 7.0, "course_deg": 90.0, "speed_kn": 10.0}


def _passing_at(x_m):
    return {**SHIP, "passes_through": {"x_m": x_m, "y_m": 0.0, "t_s": 30.0}}


def test_a_wide_abeam_pass_of_a_long_ship_is_no_contact_a_hit_is():
    t = np.arange(0.0, 60.0, 0.1)
    # we lie still at the origin heading north (3.95 x 1 m); a 200 m ship (beam 28.6 m)
    # steams east across our bow, its track x_m north of us
    own = (np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    size = (3.95, 1.0)
    # 50 m: centres 50 m apart abeam (under 2 m + half its length: a collision by the
    # centre-distance rule), hulls 50 - 14.3 - 2 m apart
    cpa, t_contact = cp.ship_pass(t, own, size, _passing_at(50.0))
    assert math.isclose(cpa, 50.0, abs_tol=1e-6) and cpa < 2.0 + SHIP["length_m"] / 2.0
    assert math.isnan(t_contact)
    # 14 m: its side (14.3 m off its centre line) runs over our bow (1.98 m ahead)
    cpa, t_contact = cp.ship_pass(t, own, size, _passing_at(14.0))
    assert cpa < 2.0 + SHIP["length_m"] / 2.0
    # its bow (100 m ahead of its centre, 5.14 m/s) reaches our track at t = 30 - 100 / 5.14 s
    assert math.isclose(t_contact, 30.0 - (100.0 + 0.5) / (10.0 * cp.KNOT), abs_tol=0.11)
    # 17 m: 0.7 m clear of the bow
    assert math.isnan(cp.ship_pass(t, own, size, _passing_at(17.0))[1])


def test_hull_rectangles_touch_by_orientation():
    # two 4 x 1 m hulls, centres 2.4 m apart along x
    z = np.zeros(1)
    east = z + math.pi / 2
    other = (z + 2.4, z, east)  # its length along y
    assert not cp.hulls_touch((z, z, east), (4.0, 1.0), other, (4.0, 1.0))[0]  # side by side
    assert cp.hulls_touch((z, z, z), (4.0, 1.0), other, (4.0, 1.0))[0]  # our bow into its side


def test_collision_causes():
    t = np.arange(0.0, 100.0, 0.1)
    moving = (t * 2.0, np.zeros_like(t))  # 2 m/s north along x
    fast, still = np.full_like(t, 2.0), np.zeros_like(t)
    # a 60 m ship crossing from the east, through (120, 0) at 60 s: far at the start
    cross = {**SHIP, "length_m": 60.0, "beam_m": 60.0 / 7.0, "course_deg": 270.0}
    cross["passes_through"] = {"x_m": 120.0, "y_m": 0.0, "t_s": 60.0}
    ships = [cross]

    def cause(speed, encounters=("crossing_port",), fault=None, ships=ships):
        return cp.collision_cause(t, moving, speed, ships, list(encounters), 0, 60.0, fault)

    assert cause(fast) == "avoidance"
    assert cause(still) == "stalled"
    assert cause(fast, ("overtaking",)) == "overtaken"
    assert cause(fast, fault=(20.0, 40.0)) == "fault"  # ended 20 s before: still counts
    assert cause(fast, fault=(10.0, 25.0)) == "avoidance"  # ended 35 s before
    # a second ship 10 m off our track at the same time
    near = {**cross, "passes_through": {"x_m": 110.0, "y_m": 10.0, "t_s": 55.0}}
    assert cause(fast, ("crossing_port", "head_on"), ships=[cross, near]) == "several_ships"
    close = {**cross, "passes_through": {"x_m": 10.0, "y_m": 0.0, "t_s": 1.0}}
    assert cause(fast, ships=[close]) == "started_close"
    # far at the start but on us within 45 s: no time either
    soon = cp.collision_cause(t, moving, fast, ships, ["crossing_port"], 0, 40.0, None)
    assert soon == "started_close"


def test_the_evaluate_suites_run_as_campaign_families():
    from avalon_tools.core.evaluation import load_scenario_dict
    from avalon_tools.verbs.evaluate import campaign_path

    specs = cp.expand(cp.load_campaign(campaign_path("suites")))
    # the 4-mark course: the shipped default scenario, its traffic and faults dropped
    course = next(s for s in specs if s.family == "course")
    data, encounters = cp.build_scenario(course)
    shipped = load_scenario_dict("default")
    assert data["route"] == shipped["route"] and len(data["route"]["waypoints"]) == 4
    assert data["environment"] == shipped["environment"] and encounters == []
    assert data["traffic"] == {"ships": []} and data["faults"] == [] and data["sim"]["seed"] == course.seed
    assert shipped["traffic"]["ships"] and shipped["faults"]
    # the kinematic encounter Monte Carlo, a few encounters of it
    enc = next(s for s in specs if s.family == "encounters")
    small = cp.RunSpec(enc.run_id, enc.family, enc.seed, {**enc.params, "encounters": 4})
    row = cp.run_one(small)
    assert row["error"] == "" and row["kinematic_encounters"] == 4
    assert 0 <= row["kinematic_collisions"] <= row["kinematic_collisions_without_avoidance"] + 4
    assert math.isfinite(row["kinematic_min_cpa_p01_m"])
    table = {r["condition"]: r for r in cp.summarize([row])}
    assert "all" not in table and table["raised"]["runs"] == 0  # no stack run in it
    assert table["kinematic encounters"]["runs_with_ships"] == 4


def test_a_gps_random_walk_run_sails_on_without_raising():
    """A robustness run (its parameters and seed as the campaign drew them) whose GPS random
    walk fed the sailor's velocity observer metres per second of sway: the explicit sway step
    went unstable and the sailor raised OverflowError 14 s into the fault."""
    spec = cp.RunSpec(
        "legs/002/00223",
        "legs",
        369770790,
        {
            "wind_kn": 18.07825343024841,
            "wind_from_deg": 47.151279816021656,
            "gust_kn": 2.7605925776923375,
            "waves_m": 0.5474564012369096,
            "wave_towards_deg": 10.929579106711799,
            "current_kn": 1.0568915994091777,
            "current_towards_deg": 286.7691194442008,
            "leg_m": 215.9009819566799,
            "twa_deg": 150.0,
            "return": False,
            "ships": 1,
            "fault": "gps_random_walk",
            "fault_time_s": 22.955490762429466,
            "mass_scale": 0.9627512803987748,
            "sail_area_scale": 1.0921433626696295,
            "rudder_area_scale": 0.962521549658175,
            "damping_scale": 0.9118496661161243,
            "duration_factor": 3.0,
            "max_duration_s": 3600.0,
            "kind": "stack",
            "course": "leg",
            "encounters": 100,
        },
    )
    row = cp.run_one(spec)
    assert row["error"] == "" and row["sim_s"] > 60.0, row["error"]
    assert row["fault_kind"] == "random_walk" and math.isfinite(row["detect_delay_s"])
