"""Sensor models (rates, noise, biases) and servos (lag, rate limit, travel)."""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest

from avalon_common.core.geodesy import LocalFrame
from avalon_sim.core._rng import stream
from avalon_sim.core.errors import SensorConfigError
from avalon_sim.core.samples import ActuatorCommand
from avalon_sim.core.sensors import (
    ActuatorSensor,
    ActuatorSensorConfig,
    GpsConfig,
    GpsFixSensor,
    GpsVelSensor,
    ImuConfig,
    ImuSensor,
    Servo,
    ServoConfig,
    WindSensor,
    WindSensorConfig,
)
from avalon_sim.core.simulation import Simulation

N = 4000


def test_gps_fix_white_noise_std_in_metres() -> None:
    frame = LocalFrame(46.5, -4.0)
    gps = GpsFixSensor(GpsConfig(pos_noise_m=2.0, pos_bias_m=0.0), frame, stream(1, "g"))
    xy = np.array(
        [frame.to_ned(f.lat, f.lon) for f in (gps.measure(0.2 * i, 100.0, -50.0) for i in range(N))]
    )
    err = xy - np.array([100.0, -50.0])
    assert np.abs(err.mean(axis=0)).max() < 4 * 2.0 / math.sqrt(N)
    assert err.std(axis=0) == pytest.approx([2.0, 2.0], rel=0.06)


def test_gps_fix_gauss_markov_bias_std_and_correlation() -> None:
    frame = LocalFrame(46.5, -4.0)
    cfg = GpsConfig(fix_rate_hz=5.0, pos_noise_m=0.0, pos_bias_m=3.0, pos_bias_tau_s=2.0)
    gps = GpsFixSensor(cfg, frame, stream(2, "g"))
    n = np.array(
        [frame.to_ned(f.lat, f.lon)[0] for f in (gps.measure(0.2 * i, 0.0, 0.0) for i in range(20000))]
    )
    assert n.std() == pytest.approx(3.0, rel=0.1)
    rho = float(np.corrcoef(n[:-1], n[1:])[0, 1])
    assert rho == pytest.approx(math.exp(-0.2 / 2.0), abs=0.02)


def test_gps_vel_noise_and_course_over_ground() -> None:
    vel = GpsVelSensor(GpsConfig(vel_noise_mps=0.1), stream(3, "v"))
    s = [vel.measure(0.0, 2.0, -2.0) for _ in range(N)]
    vn = np.array([x.vel_north for x in s])
    assert vn.std() == pytest.approx(0.1, rel=0.06)
    assert np.mean([x.sog for x in s]) == pytest.approx(math.hypot(2, 2), abs=0.01)
    assert np.mean([x.cog for x in s]) == pytest.approx(math.radians(315), abs=0.01)
    assert all(0.0 <= x.cog < 2 * math.pi for x in s)


def test_imu_noise_and_biases() -> None:
    cfg = ImuConfig(
        heading_noise=0.01,
        heading_bias=0.05,
        yaw_rate_noise=0.002,
        yaw_rate_bias=0.001,
        accel_noise=0.05,
        accel_bias=0.02,
        roll_noise=0.004,
    )
    imu = ImuSensor(cfg, stream(4, "i"))
    s = [imu.measure(0.0, 0.0, 0.1, 0.0, 0.2, 0.0, 0.0, -9.81) for _ in range(N)]
    hd = np.angle(np.exp(1j * np.array([x.heading for x in s])))  # heading 0 wraps
    assert hd.mean() == pytest.approx(0.05, abs=0.002) and hd.std() == pytest.approx(0.01, rel=0.06)
    assert all(0.0 <= x.heading < 2 * math.pi for x in s)
    yr = np.array([x.yaw_rate for x in s])
    assert yr.mean() == pytest.approx(0.201, abs=2e-4) and yr.std() == pytest.approx(0.002, rel=0.06)
    az = np.array([x.accel_z for x in s])
    assert az.mean() == pytest.approx(-9.79, abs=0.005) and az.std() == pytest.approx(0.05, rel=0.06)
    assert np.std([x.roll for x in s]) == pytest.approx(0.004, rel=0.06)


def test_wind_sensor_noise_bias_gain_and_wrap() -> None:
    cfg = WindSensorConfig(angle_noise=0.05, angle_bias=0.02, speed_noise=0.2, speed_gain=1.1)
    w = WindSensor(cfg, stream(5, "w"))
    s = [w.measure(0.0, math.pi - 0.01, 5.0) for _ in range(N)]
    ang = np.array([x.angle for x in s])
    assert np.all((ang > -math.pi) & (ang <= math.pi)) and ang.min() < 0.0  # wrapped past pi
    rel = np.angle(np.exp(1j * (ang - (math.pi - 0.01))))
    assert rel.mean() == pytest.approx(0.02, abs=0.004) and rel.std() == pytest.approx(0.05, rel=0.06)
    sp = np.array([x.speed for x in s])
    assert sp.mean() == pytest.approx(5.5, abs=0.02) and sp.std() == pytest.approx(0.2, rel=0.06)


def test_actuator_sensor_reports_measured_and_commanded() -> None:
    a = ActuatorSensor(ActuatorSensorConfig(angle_noise=0.01), stream(6, "a"))
    cmd = ActuatorCommand(0.3, -0.3, 1.0)
    s = [a.measure(1.0, 0.1, -0.1, 0.5, cmd) for _ in range(N)]
    assert np.mean([x.rudder_left for x in s]) == pytest.approx(0.1, abs=0.001)
    assert np.std([x.sail for x in s]) == pytest.approx(0.01, rel=0.06)
    assert {(x.cmd_rudder_left, x.cmd_rudder_right, x.cmd_sail) for x in s} == {(0.3, -0.3, 1.0)}


def test_bad_sensor_config_raises() -> None:
    with pytest.raises(SensorConfigError, match="rate"):
        ImuSensor(ImuConfig(rate_hz=0.0), stream(0, "i"))
    with pytest.raises(SensorConfigError, match="heading_noise"):
        ImuSensor(ImuConfig(heading_noise=-1.0), stream(0, "i"))


def test_servo_first_order_lag() -> None:
    dt, tau = 0.01, 0.2
    s = Servo(ServoConfig(tau_s=tau, rate_max=100.0, limit=1.0))
    for _ in range(int(round(tau / dt))):
        s.update(0.4, dt)
    assert s.angle == pytest.approx(0.4 * (1 - math.exp(-1.0)), rel=1e-9)
    for _ in range(500):
        s.update(0.4, dt)
    assert s.angle == pytest.approx(0.4, abs=1e-9)


def test_servo_rate_limit_and_travel_limit() -> None:
    dt = 0.02
    s = Servo(ServoConfig(tau_s=0.01, rate_max=0.5, limit=0.52))
    angles = [s.update(1.0, dt) for _ in range(100)]
    steps = np.diff([0.0] + angles)
    assert steps.max() <= 0.5 * dt + 1e-12
    assert angles[19] == pytest.approx(0.5 * 0.4)  # slewing at the limit for the first 0.4 s
    assert max(angles) == pytest.approx(0.52)  # never beyond the travel
    held = s.update(math.nan, dt)  # NaN command holds
    assert held == angles[-1]


def test_sensor_rates_in_the_simulation(scenario_dict) -> None:
    d = scenario_dict(
        sensors={
            "gps": {"fix_rate_hz": 2.0, "vel_rate_hz": 4.0},
            "imu": {"rate_hz": 50.0},
            "wind": {"rate_hz": 4.0},
            "actuators": {"rate_hz": 10.0},
        }
    )
    sim = Simulation(d)
    stamps: dict[str, list[float]] = defaultdict(list)
    for _ in range(200):  # 20 s
        for r in sim.step_control_period(ActuatorCommand(0.0, 0.0, 1.2)):
            stamps[type(r).__name__].append(r.stamp)
    expected = {
        "GpsFix": 2.0,
        "GpsVel": 4.0,
        "ImuSample": 50.0,
        "WindSample": 4.0,
        "ActuatorStateSample": 10.0,
    }
    for name, rate in expected.items():
        st = np.array(stamps[name])
        assert len(st) == pytest.approx(20.0 * rate, abs=1)
        assert np.diff(st).mean() == pytest.approx(1.0 / rate, rel=0.01)
        assert np.diff(st).max() <= 1.0 / rate + 0.02 + 1e-9  # jitter at most one physics tick


def test_measured_rudder_lags_the_command_in_the_simulation(scenario_dict) -> None:
    d = scenario_dict(
        servos={"rudder": {"tau_s": 0.05, "rate_deg_s": 30.0}},
        sensors={"actuators": {"rate_hz": 50.0, "angle_noise_deg": 0.0}},
    )
    sim = Simulation(d)
    cmd = ActuatorCommand(0.4, 0.4, 1.2)
    samples = [
        r
        for _ in range(10)
        for r in sim.step_control_period(cmd)
        if type(r).__name__ == "ActuatorStateSample"
    ]
    left = np.array([s.rudder_left for s in samples])
    assert np.all(np.diff(left) <= math.radians(30.0) * 0.02 + 1e-12)
    assert left[9] == pytest.approx(math.radians(30.0) * 0.2, rel=1e-6)  # still slewing at 0.2 s
    assert left[-1] == pytest.approx(0.4, abs=1e-3)
    assert samples[0].cmd_rudder_left == 0.4


def test_every_control_period_ends_with_the_imu_sample_at_its_end(scenario_dict) -> None:
    """The lockstep trigger: the last record of a period is the IMU sample stamped t_k."""
    ship = {"mmsi": 227000001, "course_deg": 0.0, "speed_kn": 25.0, "start": {"x_m": 0.0, "y_m": 500.0}}
    for rate in (10.0, 50.0):
        sim = Simulation(scenario_dict(sensors={"imu": {"rate_hz": rate}}, traffic={"ships": [ship]}))
        for _ in range(30):
            recs = sim.step_control_period(ActuatorCommand(0.0, 0.0, 1.2))
            assert type(recs[-1]).__name__ == "ImuSample" and recs[-1].stamp == pytest.approx(sim.t)
            stamps = [r.stamp for r in recs]
            assert stamps == sorted(stamps)
