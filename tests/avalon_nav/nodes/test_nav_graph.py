"""The ROS graph with simulator traffic: simulator (lockstep) + sailor + skipper + navigator
+ avoidance. A ship crossing from starboard on a collision course is avoided (a starboard
turn, passing astern) and the boat resumes its route to the mark."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from avalon_common.ros.qos import COMMAND, LATCHED
from avalon_msgs.msg import AvoidanceStatus, Contact, MissionStatus, SimTruth
from rosutil import ros_node, spin_until

KNOT = 1852.0 / 3600.0
SHIP = {"x": 160.0, "y": 0.0, "t": 65.0, "course_deg": 270.0, "speed_kn": 8.0, "length": 60.0, "beam": 10.0}


def scenario(tmp_path: Path, duration_s: float) -> Path:
    data = {
        "name": "crossing",
        "origin": {"lat_deg": 46.5, "lon_deg": -4.0},
        "start": {"heading_deg": 0.0, "speed_kn": 4.0, "sail_deg": 60.0},
        "environment": {
            "wind": {
                "speed_kn": 10.0,
                "from_deg": 270.0,
                "gusts": {"speed_std_kn": 0.5, "speed_tau_s": 8.0, "dir_std_deg": 2.0, "dir_tau_s": 30.0},
            }
        },
        "traffic": {
            "ships": [
                {
                    "mmsi": 227000042,
                    "name": "CROSSER",
                    "class": "A",
                    "ship_type": 70,
                    "length_m": SHIP["length"],
                    "beam_m": SHIP["beam"],
                    "course_deg": SHIP["course_deg"],
                    "speed_kn": SHIP["speed_kn"],
                    "passes_through": {"x_m": SHIP["x"], "y_m": SHIP["y"], "t_s": SHIP["t"]},
                }
            ]
        },
        "route": {"radius_m": 15.0, "waypoints": [{"name": "N", "x_m": 330.0, "y_m": 0.0}]},
        "sim": {
            "physics_dt_s": 0.02,
            "control_period_s": 0.1,
            "integrator": "thesis",
            "seed": 3,
            "duration_s": duration_s,
        },
    }
    p = tmp_path / "crossing.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def ship_at(t: np.ndarray) -> np.ndarray:
    v = SHIP["speed_kn"] * KNOT
    c = math.radians(SHIP["course_deg"])
    return np.stack(
        [SHIP["x"] + v * math.cos(c) * (t - SHIP["t"]), SHIP["y"] + v * math.sin(c) * (t - SHIP["t"])],
        axis=-1,
    )


def test_crossing_ship_avoided_and_route_resumed(procs, tmp_path: Path):
    duration = 400.0  # upper bound: the test stops once the mark is reached
    sc = scenario(tmp_path, duration)
    sim_time = ("-p", "use_sim_time:=true")
    # the whole graph in lockstep, as the sim profile runs it (without the health monitor),
    # so the encounter plays out the same on a loaded machine
    heading = ("-p", "lockstep_inputs:=[nav/heading_cmd@0.2]")
    for pkg, exe, extra in (
        ("avalon_control", "sailor", heading),
        ("avalon_nav", "skipper", heading + ("-p", "status_rate_hz:=5.0")),
        ("avalon_nav", "navigator", ("-p", "lockstep_inputs:=[avoidance/status@1.0]")),
        ("avalon_nav", "avoidance", heading),
    ):
        procs.run_node(pkg, exe, *sim_time, *extra, log=tmp_path / f"{exe}.log")
    with ros_node("t_graph") as (node, ex):
        truth: list = []
        status: list = []
        avoid: list = []
        node.create_subscription(SimTruth, "sim/truth", truth.append, COMMAND)
        node.create_subscription(MissionStatus, "mission/status", status.append, LATCHED)
        node.create_subscription(AvoidanceStatus, "avoidance/status", avoid.append, COMMAND)
        procs.run_node(
            "avalon_sim",
            "simulator",
            "-p",
            f"scenario:={sc}",
            "-p",
            "mode:=lockstep",
            "-p",
            f"duration_s:={duration}",
            "-p",
            "exit_at_end:=true",
            "-p",
            "lockstep_timeout_s:=2.0",
            "-p",
            "lockstep_topics:=[control/actuators, nav/heading_cmd@0.2, "
            "avoidance/status@1.0, mission/status@0.2]",
            log=tmp_path / "simulator.log",
        )
        done = spin_until(ex, lambda: any(st.marks_reached >= 1 for st in status), 600.0)
        logs = "\n".join(f"--- {p.name}\n{p.read_text()[-1500:]}" for p in sorted(tmp_path.glob("*.log")))
        assert done, logs
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in truth])
    boat = np.array([[m.x, m.y] for m in truth])
    dist = np.hypot(*(ship_at(t) - boat).T)
    k = int(np.argmin(dist))
    # Avoidance acted on the crossing ship (give-way: it is on our starboard side).
    active = [a for a in avoid if a.active]
    assert active, logs
    sits = {c.situation for a in active for c in a.contacts if c.mmsi == 227000042}
    assert Contact.SITUATION_CROSSING_GIVE_WAY in sits
    # No collision: more than both hulls plus a margin at the closest approach...
    assert dist[k] > 0.5 * math.hypot(SHIP["length"], SHIP["beam"]) + 15.0, (dist[k], t[k])
    # ...and we passed astern of it (its rear semicircle at the closest approach).
    v_ship = np.array(
        [math.cos(math.radians(SHIP["course_deg"])), math.sin(math.radians(SHIP["course_deg"]))]
    )
    assert (boat[k] - ship_at(t[k])) @ v_ship < 0.0
    t_on = min(a.header.stamp.sec + 1e-9 * a.header.stamp.nanosec for a in active)
    print(
        f"closest approach {dist[k]:.1f} m at t = {t[k]:.1f} s; avoidance first active at {t_on:.1f} s: "
        f"{active[0].reason}"
    )
    # Route resumed: the mark was reached after the ship had passed (the wait above).
    assert t[-1] > t[k]
