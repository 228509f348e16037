"""HealthMonitor: ties the sensor residuals, heartbeats, stability residual, steering
limit-cycle detector, blocked-rudder detector and fail-safe policy together. Pure Python; the ROS node
feeds it and publishes
the :class:`HealthReport` as ``diagnostics`` and ``health/status``.

Inputs (times in s on one clock, e.g. sim time; units SI, angles rad):

* ``feed("gps", t, (lat_deg, lon_deg[, horizontal_std_m]))`` - position fix (NaN = no fix)
* ``feed("gps_vel", t, (sog_mps, cog_rad))`` - velocity over ground (evidence only)
* ``feed("imu", t, (heading_rad, yaw_rate_rad_s[, roll_rad]))``
* ``feed("wind", t, (angle_rad, speed_mps))`` - apparent wind
* ``feed("water_speed", t, (speed_mps,))`` - log / speed through water (evidence only)
* ``feed_heartbeat(node, seq, t, pid=None)``
* ``feed_command(t, rudder_left, rudder_right, sail)`` - the controller's command
* ``feed_actuator_state(t, rudder_left, rudder_right, sail, cmd_left, cmd_right)``
* ``restart_result(node, t, ok, message)`` - the launcher's answer to a restart request
* ``tick(t) -> HealthReport`` at the monitor rate (10 Hz nominal).

Evidence for the freeze residuals comes from the other streams: the GPS should move when
the water speed or GPS speed over ground is >= ``moving_speed_mps``; the IMU heading should
turn when its own yaw rate says so (beyond a dead band) or the course over ground (above
``cog_evidence_speed_mps``) turns; the apparent wind should change when the boat turns or
moves in more than a calm. A moored or becalmed boat gives no evidence, so it never shows
a freeze. A faulted sensor is no evidence for another (the GPS velocity of a faulted GPS
proves nothing about the IMU or the wind; a faulted IMU's yaw rate nothing about the wind).

The system is unstable (``HealthReport.unstable``, WARN) when the yaw-rate residual
(:mod:`stability`, needs a predictor) or the steering limit-cycle detector
(:mod:`limit_cycle`, fed the commanded rudder and the IMU yaw rate; works without a
predictor) says so; ``HealthReport.unstable_reason`` names the cause, while
``HealthReport.stability`` stays the residual's own status.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from avalon_common.core.angles import wrap_2pi
from avalon_common.core.geodesy import LocalFrame

from .blocked_rudder import BlockedRudderConfig, BlockedRudderDetector, BlockedRudderStatus
from .common import FaultKind, HealthError, HealthEvent, Level, require_positive
from .failsafe import DeadReckoner, FailsafeConfig, FailsafeDecision, FailsafeInputs, FailsafePolicy
from .heartbeats import (
    HeartbeatConfig,
    HeartbeatMonitor,
    NodeStatus,
    ProcStateFn,
    RestartRequest,
    read_proc_state,
)
from .limit_cycle import LimitCycleConfig, LimitCycleDetector, LimitCycleStatus
from .sensor_checks import (
    GpsCheckConfig,
    GpsChecker,
    ImuCheckConfig,
    ImuChecker,
    SensorCheckConfig,
    SensorChecker,
    SensorStatus,
    WindCheckConfig,
    WindChecker,
    wind_evidence_rate,
)
from .stability import (
    StabilityConfig,
    StabilityMonitor,
    StabilityStatus,
    YawPredictor,
    true_wind_from_apparent,
    yaw_inputs_from_measurements,
)

SENSORS = ("gps", "imu", "wind")
EVIDENCE = ("gps_vel", "water_speed")


@dataclass(frozen=True)
class MonitorConfig:
    """Everything the monitor needs; each part has its own dataclass with defaults.

    ``sensors`` the monitored sensor streams (others fed are ignored); ``expected_nodes``
    nodes reported STALE if never heard; evidence thresholds in m/s, rad/s, s.
    """

    sensors: tuple[str, ...] = SENSORS
    gps: GpsCheckConfig = field(default_factory=GpsCheckConfig)
    imu: ImuCheckConfig = field(default_factory=ImuCheckConfig)
    wind: WindCheckConfig = field(default_factory=WindCheckConfig)
    heartbeat: HeartbeatConfig = field(default_factory=HeartbeatConfig)
    expected_nodes: tuple[str, ...] = ()
    stability: StabilityConfig = field(default_factory=StabilityConfig)
    limit_cycle: LimitCycleConfig = field(default_factory=LimitCycleConfig)
    rudder: BlockedRudderConfig = field(default_factory=BlockedRudderConfig)
    failsafe: FailsafeConfig = field(default_factory=FailsafeConfig)
    evidence_max_age_s: float = 5.0
    moving_speed_mps: float = 0.5
    yaw_rate_deadband_rad_s: float = 0.02
    cog_evidence_speed_mps: float = 2.0  # COG below this is too noisy to prove a turn
    # GPS COG is noisy (~3 deg at 2 m/s) and swings with the waves' orbital velocity (in
    # 1 m / 3.5 s waves a 3 s average still moved it 0.2 rad while the heading held, a false
    # IMU freeze): smooth over more than a wave period before using it as turn evidence
    cog_smoothing_s: float = 8.0

    def __post_init__(self) -> None:
        for s in self.sensors:
            if s not in SENSORS:
                raise HealthError(f"unknown sensor {s!r} in sensors (known: {', '.join(SENSORS)})")
        for name in ("evidence_max_age_s", "moving_speed_mps", "cog_evidence_speed_mps", "cog_smoothing_s"):
            require_positive(name, getattr(self, name))


@dataclass(frozen=True)
class DeadReckoningStatus:
    """Dead-reckoned position: local NED ``x``/``y`` m from the first fix, ``lat``/``lon``
    deg, ``since_fix_s`` since the trusted fix it starts from; ``active`` when the GPS is
    faulted and this position replaces it."""

    active: bool
    x: float
    y: float
    lat: float
    lon: float
    since_fix_s: float


@dataclass(frozen=True)
class HealthReport:
    """Everything one tick found.

    ``level`` worst of all (STALE counts as ERROR here); per-sensor and per-node statuses;
    the yaw-rate residual (None without a predictor); the steering limit cycle (their
    union is :attr:`unstable`); both rudders; the fail-safe decision; dead
    reckoning; the last good true wind (speed m/s, FROM direction compass rad, t s);
    the course over ground to steer by when the IMU is out (compass rad, NaN unknown);
    restart requests to execute now; events since the previous tick.
    """

    t: float
    level: Level
    sensors: dict[str, SensorStatus]
    nodes: dict[str, NodeStatus]
    stability: StabilityStatus | None
    rudders: BlockedRudderStatus
    failsafe: FailsafeDecision
    dead_reckoning: DeadReckoningStatus
    last_good_true_wind: tuple[float, float, float]
    heading_from_cog: float
    restart_requests: tuple[RestartRequest, ...]
    events: tuple[HealthEvent, ...]
    limit_cycle: LimitCycleStatus | None = None

    @property
    def unstable(self) -> bool:
        """The system stability flag: yaw-rate residual or steering limit cycle."""
        return bool(
            (self.stability is not None and self.stability.unstable)
            or (self.limit_cycle is not None and self.limit_cycle.active)
        )

    @property
    def unstable_reason(self) -> str:
        """Why :attr:`unstable` is set, one line ("" when stable)."""
        reasons = []
        if self.stability is not None and self.stability.unstable:
            reasons.append(self.stability.reason)
        if self.limit_cycle is not None and self.limit_cycle.active:
            reasons.append(self.limit_cycle.reason)
        return "; ".join(r for r in reasons if r)

    def alarms(self) -> dict[str, tuple[FaultKind, ...]]:
        """Sensors not OK with their fault kinds (handy for tests and logs)."""
        return {n: s.faults for n, s in self.sensors.items() if s.level != Level.OK}


class HealthMonitor:
    """See the module docstring. ``predictor`` enables the stability residual (eq. 26-28);
    ``proc_state`` is the injectable /proc reader for dead-vs-hung."""

    def __init__(
        self,
        config: MonitorConfig | None = None,
        predictor: YawPredictor | None = None,
        proc_state: ProcStateFn = read_proc_state,
    ) -> None:
        self.config = c = config or MonitorConfig()
        self.checkers: dict[str, SensorChecker] = {}
        if "gps" in c.sensors:
            self.checkers["gps"] = GpsChecker(c.gps)
        if "imu" in c.sensors:
            self.checkers["imu"] = ImuChecker(c.imu)
        if "wind" in c.sensors:
            self.checkers["wind"] = WindChecker(c.wind)
        self.heartbeats = HeartbeatMonitor(c.heartbeat, c.expected_nodes, proc_state)
        self.stability = StabilityMonitor(predictor, c.stability) if predictor else None
        self.limit_cycle = LimitCycleDetector(c.limit_cycle)
        self.rudders = BlockedRudderDetector(c.rudder)
        self.policy = FailsafePolicy(c.failsafe)
        self.dr = DeadReckoner()
        self.frame: LocalFrame | None = None
        self._events: list[HealthEvent] = []
        self._requests: list[RestartRequest] = []
        # latest evidence / inputs: (t, value...)
        self.gps_vel = (math.nan, math.nan, math.nan)  # t, sog, cog
        self.water_speed = (math.nan, math.nan)  # t, speed
        self.imu = (math.nan, math.nan, math.nan, math.nan)  # t, heading, yaw rate, roll
        self.wind = (math.nan, math.nan, math.nan)  # t, angle, speed
        self.command = (math.nan, 0.0, 0.0, 0.0)  # t, left, right, sail
        self.measured_sail = math.nan
        self.cog_smooth = (math.nan, math.nan, math.nan)  # t, sin, cos (EWMA)
        self.last_good_true_wind = (math.nan, math.nan, math.nan)
        self.last_good_sog = math.nan

    def reconfigure(self, config: MonitorConfig, predictor: YawPredictor | None) -> None:
        """Apply a new configuration at run time (a parameter change), keeping what was learnt.

        Heartbeat counters (their countdowns moved by the change), rudder trackers, the
        fail-safe mode and the latest inputs carry on under the new limits. A sensor whose
        check configuration changed restarts its checks (its thresholds are built into
        them), as do the yaw-rate window when the stability settings or the predictor
        changed and the limit-cycle detector when its settings changed: each then judges
        afresh from the next samples. ``config.sensors`` and ``config.expected_nodes`` must
        be the running ones (fixed at start-up); HealthError otherwise.
        """
        old = self.config
        if config.sensors != old.sensors:
            raise HealthError(f"sensors are fixed at start-up ({', '.join(old.sensors)})")
        if config.expected_nodes != old.expected_nodes:
            raise HealthError("expected_nodes are fixed at start-up")
        for name, checker in self.checkers.items():
            new_check: SensorCheckConfig = getattr(config, name)
            if new_check != checker.config:
                checker.config = new_check
                checker.reset()
        self.heartbeats.set_config(config.heartbeat)
        if predictor is None:
            self.stability = None
        elif (
            self.stability is None
            or self.stability.predictor is not predictor
            or config.stability != old.stability
        ):
            self.stability = StabilityMonitor(predictor, config.stability)
        if config.limit_cycle != old.limit_cycle:
            self.limit_cycle = LimitCycleDetector(config.limit_cycle)
        for tracker in (self.rudders.left, self.rudders.right):
            tracker.config = config.rudder
        self.rudders.config = config.rudder
        self.policy.config = config.failsafe
        self.config = config

    # ------------------------------------------------------------------ internals
    def _fresh(self, t_sample: float, t: float) -> bool:
        return math.isfinite(t_sample) and 0.0 <= t - t_sample <= self.config.evidence_max_age_s

    def _sensor_ok(self, name: str) -> bool:
        ch = self.checkers.get(name)
        return ch is not None and ch.level in (Level.OK, Level.WARN)

    def _gps_trusted(self) -> bool:
        """The GPS is not checked, or its check passes (OK or WARN)."""
        return "gps" not in self.checkers or self._sensor_ok("gps")

    def _speed_evidence(self, t: float, own_check: bool = False) -> float:
        """Best non-position evidence of the boat's speed, m/s (0 when none). A faulted
        GPS's velocity is evidence only for the GPS's own freeze check (a frozen receiver
        keeps its last speed: that is how its freeze shows), never for another sensor's."""
        speeds = []
        if self._fresh(self.water_speed[0], t) and math.isfinite(self.water_speed[1]):
            speeds.append(self.water_speed[1])
        gps_ok = own_check or self._gps_trusted()
        if gps_ok and self._fresh(self.gps_vel[0], t) and math.isfinite(self.gps_vel[1]):
            speeds.append(self.gps_vel[1])
        return max(speeds) if speeds else 0.0

    def _cog_evidence(self, t: float) -> float:
        """The smoothed GPS course, compass rad, as turn evidence; NaN when stale, too slow
        for a course, or from a faulted GPS (a random walk's course turns wildly while the
        boat holds its heading: no evidence of an IMU freeze)."""
        ts, s, c = self.cog_smooth
        if not self._fresh(ts, t) or not self._fresh(self.gps_vel[0], t) or not self._gps_trusted():
            return math.nan
        if not self.gps_vel[1] >= self.config.cog_evidence_speed_mps:
            return math.nan
        return wrap_2pi(math.atan2(s, c))

    def _dr_speed(self, t: float) -> float:
        if self._fresh(self.water_speed[0], t) and math.isfinite(self.water_speed[1]):
            return self.water_speed[1]
        return self.last_good_sog

    # ------------------------------------------------------------------ inputs
    def feed(self, sensor: str, t: float, value: Sequence[float]) -> None:
        """One sensor message at ``t`` s (see the module docstring for the value tuples)."""
        if sensor == "gps_vel":
            if len(value) != 2:
                raise HealthError(f"gps_vel value needs 2 fields (sog, cog), got {len(value)}")
            sog, cog = float(value[0]), float(value[1])
            self.gps_vel = (t, sog, cog)
            # the smoothed course takes only trusted samples: after a GPS fault the first good
            # one outweighs the old average (its weight grows with the gap), no faulty course
            # lingers for a smoothing time
            if math.isfinite(sog) and math.isfinite(cog) and self._gps_trusted():
                ts, s, c = self.cog_smooth
                a = (
                    1.0
                    if not math.isfinite(ts)
                    else 1.0 - math.exp(-max(t - ts, 0.0) / self.config.cog_smoothing_s)
                )
                s = math.sin(cog) if not math.isfinite(s) else s + a * (math.sin(cog) - s)
                c = math.cos(cog) if not math.isfinite(c) else c + a * (math.cos(cog) - c)
                self.cog_smooth = (t, s, c)
            if math.isfinite(sog) and self._sensor_ok("gps"):
                self.last_good_sog = sog
            return
        if sensor == "water_speed":
            if len(value) != 1:
                raise HealthError(f"water_speed value needs 1 field, got {len(value)}")
            self.water_speed = (t, float(value[0]))
            return
        if sensor not in SENSORS:
            raise HealthError(f"unknown sensor {sensor!r} (known: {', '.join(SENSORS + EVIDENCE)})")
        if sensor == "imu":
            if len(value) not in (2, 3):
                raise HealthError(f"imu value needs 2 or 3 fields, got {len(value)}")
            roll = float(value[2]) if len(value) == 3 else math.nan
            self.imu = (t, float(value[0]), float(value[1]), roll)
            value = value[:2]
        elif sensor == "wind":
            if len(value) != 2:
                raise HealthError(f"wind value needs 2 fields (angle, speed), got {len(value)}")
            self.wind = (t, float(value[0]), float(value[1]))
        checker = self.checkers.get(sensor)
        if checker is None:
            return
        if sensor == "gps":
            self._feed_gps(checker, t, value)
        elif sensor == "imu":
            self._feed_imu(checker, t, value)
        else:
            self._feed_wind(checker, t, value)

    def _feed_gps(self, ch: SensorChecker, t: float, value: Sequence[float]) -> None:
        speed = self._speed_evidence(t, own_check=True)
        rate = speed if speed >= self.config.moving_speed_mps else 0.0
        freeze_was = ch.freeze.latch.active
        self._events += ch.update(t, value, evidence_rate=rate)
        lat, lon = float(value[0]), float(value[1])
        if self.frame is None and ch.last_accepted and ch.level == Level.OK:
            self.frame = LocalFrame(lat, lon)
        if self.frame is None:
            return
        if ch.freeze.latch.active and not freeze_was and ch.last_good is not None:
            # freeze found late: dead-reckon from the run's first (last real) sample
            t0, v0 = ch.last_good
            self.dr.fix(t0, *self.frame.to_ned(v0[0], v0[1]))
        elif ch.last_accepted and ch.level == Level.OK:
            self.dr.fix(t, *self.frame.to_ned(lat, lon))

    def _feed_imu(self, ch: SensorChecker, t: float, value: Sequence[float]) -> None:
        c = self.config
        yaw_rate = float(value[1])
        rate = yaw_rate if math.isfinite(yaw_rate) and abs(yaw_rate) > c.yaw_rate_deadband_rad_s else 0.0
        self._events += ch.update(t, value, evidence_rate=rate, evidence_angle=self._cog_evidence(t))
        heading = float(value[0])
        if ch.level == Level.OK:
            self.dr.motion(t, heading, self._dr_speed(t))
        elif not self._sensor_ok("imu") and self._sensor_ok("gps"):
            cog = self._cog_evidence(t)
            if math.isfinite(cog):
                self.dr.motion(t, cog, self._dr_speed(t))
        self._update_stability(t, heading, yaw_rate)
        self._update_limit_cycle(t, yaw_rate)

    def _feed_wind(self, ch: SensorChecker, t: float, value: Sequence[float]) -> None:
        c = self.config
        wcfg: WindCheckConfig = ch.config  # type: ignore[assignment]
        angle, speed = float(value[0]), float(value[1])
        yaw = self.imu[2] if self._fresh(self.imu[0], t) and self._sensor_ok("imu") else math.nan
        rate = wind_evidence_rate(wcfg, speed, yaw, self._speed_evidence(t), c.moving_speed_mps)
        becalmed = isinstance(ch, WindChecker) and ch.becalmed
        self._events += ch.update(
            t, value, evidence_rate=rate, exempt_invalid=becalmed, zero_plausible=becalmed
        )
        if (
            ch.level == Level.OK
            and ch.last_accepted
            and self._sensor_ok("imu")
            and self._fresh(self.imu[0], t)
        ):
            sog, cog = (self.gps_vel[1], self.gps_vel[2]) if self._fresh(self.gps_vel[0], t) else (0.0, 0.0)
            if not math.isfinite(cog):
                sog, cog = 0.0, 0.0
            tws, twd = true_wind_from_apparent(self.imu[1], sog, cog, angle, speed)
            if math.isfinite(tws):
                self.last_good_true_wind = (tws, twd, t)

    def _rudder_inputs(self) -> tuple[float, float]:
        """Commanded rudders, a blocked one replaced by its estimated angle (eq. 29)."""
        left, right = self.command[1], self.command[2]
        st = self.rudders.status()
        if st.left.blocked:
            left = st.left.angle
        if st.right.blocked:
            right = st.right.angle
        return left, right

    def _update_stability(self, t: float, heading: float, yaw_rate: float) -> None:
        if self.stability is None:
            return
        sog, cog = self.gps_vel[1], self.gps_vel[2]
        gps_good = self._fresh(self.gps_vel[0], t) and self._sensor_ok("gps")
        # the model's yaw moment scales with the speed through the water, which only the GPS
        # gives: without a good one (lost, stale, faulted) the prediction would be that of a
        # boat at rest (u = v = 0) and the residual would flag every turn, so it pauses; a
        # monitor configured without a GPS predicts at rest throughout
        usable = (
            self._sensor_ok("imu")
            and self._fresh(self.wind[0], t)
            and self._sensor_ok("wind")
            and math.isfinite(self.command[0])
            and ("gps" not in self.checkers or (gps_good and math.isfinite(sog) and math.isfinite(cog)))
        )
        if not usable:
            self.stability.reset()
            return
        if not gps_good:
            sog, cog = math.nan, math.nan
        left, right = self._rudder_inputs()
        sail = self.measured_sail if math.isfinite(self.measured_sail) else self.command[3]
        inputs = yaw_inputs_from_measurements(
            heading, yaw_rate, sog, cog, self.wind[1], self.wind[2], left, right, sail, self.imu[3]
        )
        self._events += self.stability.update(t, inputs, yaw_rate)

    def _update_limit_cycle(self, t: float, yaw_rate: float) -> None:
        """The commanded rudder (mean of both, rad) against the IMU yaw rate; a faulty IMU
        or a command older than the detector's ``max_gap_s`` resets its window."""
        cmd_t = self.command[0]
        fresh = math.isfinite(cmd_t) and 0.0 <= t - cmd_t <= self.config.limit_cycle.max_gap_s
        rudders = [u for u in self.command[1:3] if math.isfinite(u)]
        rudder = sum(rudders) / len(rudders) if rudders else math.nan
        if not (fresh and self._sensor_ok("imu")):
            rudder = math.nan  # resets the window (and clears the flag)
        self._events += self.limit_cycle.update(t, rudder, yaw_rate)

    def feed_heartbeat(
        self, node: str, seq: int, t: float, pid: int | None = None, finished: bool = False
    ) -> None:
        """A heartbeat from ``node`` (sequence number ``seq``, optional process id;
        ``finished``: the node ends on purpose)."""
        self._events += self.heartbeats.heartbeat(node, seq, t, pid, finished)

    def feed_command(self, t: float, rudder_left: float, rudder_right: float, sail: float) -> None:
        """The controller's actuator command (rad)."""
        self.command = (t, float(rudder_left), float(rudder_right), float(sail))

    def feed_actuator_state(
        self,
        t: float,
        rudder_left: float,
        rudder_right: float,
        sail: float,
        cmd_left: float = math.nan,
        cmd_right: float = math.nan,
    ) -> None:
        """Measured actuator angles (rad) and, if the servo reports them, the commands it
        follows; otherwise the last :meth:`feed_command` is used."""
        cl = cmd_left if math.isfinite(cmd_left) else self.command[1]
        cr = cmd_right if math.isfinite(cmd_right) else self.command[2]
        self.measured_sail = float(sail)
        self._events += self.rudders.update(t, cl, cr, float(rudder_left), float(rudder_right))

    def restart_result(self, node: str, t: float, ok: bool, message: str = "") -> None:
        """Outcome of executing a :class:`RestartRequest`."""
        self._events += self.heartbeats.restart_result(node, t, ok, message)

    # ------------------------------------------------------------------ tick
    def tick_heartbeats(self, wall_t: float) -> list[RestartRequest]:
        """Advance only the heartbeat counters, on their own (wall) clock.

        Process liveness is a wall-clock matter: under an accelerated sim clock a node that
        is descheduled for 100 ms misses a second of sim-time heartbeats, and a restart
        takes wall seconds. A node on sim time therefore feeds heartbeats with wall times,
        calls this from a steady timer and ``tick(t, heartbeats=False)`` for the rest.
        Returns the restart requests to execute now; events go into the next report.
        """
        requests, ev = self.heartbeats.tick(wall_t)
        self._events += ev
        return requests

    def tick(self, t: float, heartbeats: bool = True) -> HealthReport:
        """Advance the counters and stale checks, decide the fail-safe mode, report.

        ``heartbeats=False`` when :meth:`tick_heartbeats` runs the counters separately."""
        requests: list[RestartRequest] = []
        if heartbeats:
            requests, ev = self.heartbeats.tick(t)
            self._events += ev
        for ch in self.checkers.values():
            self._events += ch.tick(t)
        sensors = {n: ch.status() for n, ch in self.checkers.items()}

        def faulted(name: str) -> bool:
            s = sensors.get(name)
            return s is not None and s.level in (Level.ERROR, Level.STALE)

        sog = self.gps_vel[1] if self._fresh(self.gps_vel[0], t) and not faulted("gps") else math.nan
        rudders = self.rudders.status()
        inputs = FailsafeInputs(
            gps_fault=faulted("gps"),
            imu_fault=faulted("imu"),
            wind_fault=faulted("wind"),
            sog_mps=sog,
            failed_nodes=tuple(self.heartbeats.failed_nodes()),
            blocked_rudders=len(rudders.blocked),
        )
        decision, ev = self.policy.update(t, inputs)
        self._events += ev
        nodes = self.heartbeats.status()

        x, y = self.dr.position(t)
        lat = lon = math.nan
        gps_good = self.checkers["gps"].last_good if "gps" in self.checkers else None
        if inputs.gps_fault and self.frame is not None and math.isfinite(x):
            lat, lon = self.frame.to_geodetic(x, y)
        elif gps_good is not None:
            lat, lon = gps_good[1][0], gps_good[1][1]  # no conversion needed: the fix
        dr = DeadReckoningStatus(inputs.gps_fault, x, y, lat, lon, self.dr.since_fix_s(t))
        cog = self.gps_vel[2] if (self._fresh(self.gps_vel[0], t) and not faulted("gps")) else math.nan

        levels = [s.level for s in sensors.values()] + [n.level for n in nodes.values()]
        cycle = self.limit_cycle.status()
        stability = self.stability.status() if self.stability else None
        if (stability is not None and stability.unstable) or cycle.active:
            levels.append(Level.WARN)
        if rudders.blocked:
            levels.append(Level.WARN if len(rudders.blocked) == 1 else Level.ERROR)
        worst = Level.OK
        for lv in levels:
            eff = Level.ERROR if lv == Level.STALE else lv
            worst = max(worst, eff)
        report = HealthReport(
            t=t,
            level=Level(worst),
            sensors=sensors,
            nodes=nodes,
            stability=stability,
            rudders=rudders,
            failsafe=decision,
            dead_reckoning=dr,
            last_good_true_wind=self.last_good_true_wind,
            heading_from_cog=cog,
            restart_requests=tuple(self._requests + requests),
            events=tuple(self._events),
            limit_cycle=cycle,
        )
        self._events = []
        self._requests = []
        return report
