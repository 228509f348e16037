"""The three-ship crossing (tests/avalon_health/data/three-ship-crossing.yaml) sailed by the
whole stack (avalon_tools' batch StackController, the cores the ROS graph runs), shortened
to its avoidance manoeuvre: the jibe away from a crossing ship raises no health flag.
Simulation seconds; seeded, so the run is the same every time."""

from __future__ import annotations

import math
from pathlib import Path

import yaml

from avalon_sim.core.scenario import load_scenario
from avalon_sim.core.simulation import run_closed_loop
from avalon_tools.core.batch import StackController

DATA = Path(__file__).resolve().parents[1] / "data"
T_SHORTENED_S = 550.0  # the full scenario's time the shortened one starts at


def test_shortened_scenario_is_the_full_one_at_550_s():
    full = yaml.safe_load((DATA / "three-ship-crossing.yaml").read_text())
    short = yaml.safe_load((DATA / "three-ship-crossing-jibe.yaml").read_text())
    for key in ("origin", "environment", "route"):
        assert short[key] == full[key], key
    for a, b in zip(full["traffic"]["ships"], short["traffic"]["ships"], strict=True):
        assert {k: v for k, v in a.items() if k != "start"} == {k: v for k, v in b.items() if k != "start"}
        # ships sail straight: the shortened start is the full start 550 s on
        speed_mps, course = a["speed_kn"] * 1852.0 / 3600.0, math.radians(a["course_deg"])
        x = a["start"]["x_m"] + speed_mps * math.cos(course) * T_SHORTENED_S
        y = a["start"]["y_m"] + speed_mps * math.sin(course) * T_SHORTENED_S
        assert math.hypot(b["start"]["x_m"] - x, b["start"]["y_m"] - y) < 0.1


def test_avoidance_jibe_in_the_three_ship_crossing_raises_no_flag():
    sc = load_scenario(DATA / "three-ship-crossing-jibe.yaml")
    stack = StackController(sc)
    run_closed_loop(sc, stack)
    events = [(round(e.t, 1), e.kind, e.text) for e in stack.events]
    # the manoeuvre happened: avoidance on, and a jibe onto the evasive heading
    assert any(k == "avoidance" and text.startswith("ON") for _, k, text in events), events
    assert any(k == "jibe" for _, k, _ in events), events
    flags = [e for e in events if e[1] in ("fault_detected", "failsafe")]
    assert flags == [], events
    rep = stack.last_health
    assert rep is not None and not rep.unstable and rep.failsafe.mode.value == "normal"
