"""HealthReport (pure core) -> avalon_msgs/HealthStatus and diagnostic_msgs/DiagnosticStatus tasks."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from avalon_msgs.msg import HealthStatus, NodeHealth, SensorHealth

from ..core.blocked_rudder import RudderStatus
from ..core.common import FaultKind, HealthEvent, Level
from ..core.failsafe import FailsafeMode
from ..core.heartbeats import NodeState, NodeStatus
from ..core.limit_cycle import LimitCycleStatus
from ..core.monitor import HealthReport
from ..core.sensor_checks import SensorStatus
from ..core.stability import StabilityStatus

FAILSAFE = {
    FailsafeMode.NORMAL: HealthStatus.FAILSAFE_NONE,
    FailsafeMode.DEAD_RECKONING: HealthStatus.FAILSAFE_GPS_DEAD_RECKONING,
    FailsafeMode.COG_HEADING: HealthStatus.FAILSAFE_IMU_COG_HEADING,
    FailsafeMode.LAST_GOOD_WIND: HealthStatus.FAILSAFE_WIND_LAST_GOOD,
    FailsafeMode.SAFE: HealthStatus.FAILSAFE_SAFE_SAIL,
}

# DRIFT (heading vs integrated yaw rate) is a random walk, reported like JUMP.
FAULT_BITS = {
    FaultKind.JUMP: SensorHealth.FAULT_JUMP,
    FaultKind.DRIFT: SensorHealth.FAULT_JUMP,
    FaultKind.FREEZE: SensorHealth.FAULT_FREEZE,
    FaultKind.ZERO: SensorHealth.FAULT_ZERO,
    FaultKind.STALE: SensorHealth.FAULT_STALE,
    FaultKind.INVALID: SensorHealth.FAULT_INVALID,
}


def fault_bits(faults: tuple[FaultKind, ...]) -> int:
    """Bitmask of SensorHealth.FAULT_* for the latched fault kinds."""
    bits = 0
    for f in faults:
        bits |= FAULT_BITS[f]
    return bits


def sensor_health(s: SensorStatus, t: float) -> SensorHealth:
    """One sensor's status -> avalon_msgs/SensorHealth (age, fault_since in s)."""
    last = s.values.get("last_msg_t", math.nan)
    since = min(s.detected_at.values()) if s.detected_at else math.nan
    return SensorHealth(
        name=s.name,
        level=int(s.level),
        faults=fault_bits(s.faults),
        residual=float(s.residual),
        age=float(t - last) if math.isfinite(last) else math.nan,
        fault_since=float(since),
    )


def node_health(n: NodeStatus, t: float) -> NodeHealth:
    """One node's status -> avalon_msgs/NodeHealth."""
    return NodeHealth(
        name=n.name,
        level=int(n.level),
        alive=n.state == NodeState.ALIVE,
        hung=n.state == NodeState.HUNG,
        restarts_requested=n.restarts_requested,
        heartbeat_age=float(t - n.last_heartbeat_t) if math.isfinite(n.last_heartbeat_t) else math.nan,
    )


def event_text(e: HealthEvent) -> str:
    """One line for logs and HealthStatus.last_event."""
    return f"{e.t:.2f} {e.source}: {e.from_state} -> {e.to_state} ({e.reason})"


def report_to_status(r: HealthReport, stamp: Time, last_event: str) -> HealthStatus:
    """HealthReport -> avalon_msgs/HealthStatus."""
    msg = HealthStatus()
    msg.header.stamp = stamp
    msg.level = int(r.level)
    msg.failsafe = FAILSAFE[r.failsafe.mode]
    msg.sensors = [sensor_health(s, r.t) for s in r.sensors.values()]
    msg.nodes = [node_health(n, r.t) for n in r.nodes.values()]
    # the residual's flag or a steering limit cycle (no field of its own in HealthStatus:
    # the diagnostics' stability and limit cycle tasks say which)
    msg.unstable = r.unstable
    msg.limit_cycle = r.limit_cycle is not None and r.limit_cycle.active
    msg.yaw_rate_residual = float(r.stability.e_si) if r.stability is not None else math.nan
    blocked = r.rudders.blocked
    msg.rudder_blocked = bool(blocked)
    msg.blocked_rudder = (
        HealthStatus.RUDDER_RIGHT if blocked and blocked[0][0] == "right" else HealthStatus.RUDDER_LEFT
    )
    msg.blocked_rudder_angle = float(blocked[0][1]) if blocked else math.nan
    dr = r.dead_reckoning
    msg.dead_reckoning_latitude = float(dr.lat) if dr.active else math.nan
    msg.dead_reckoning_longitude = float(dr.lon) if dr.active else math.nan
    wind_faulty = r.failsafe.wind_source == "last_good"
    tws, twd, _ = r.last_good_true_wind
    msg.last_good_true_wind_speed = float(tws) if wind_faulty else math.nan
    msg.last_good_true_wind_direction = float(twd) if wind_faulty else math.nan
    msg.last_event = last_event
    return msg


def _level(lv: Level) -> bytes:
    return bytes([int(lv)])


def _kv(values: dict[str, object]) -> list[KeyValue]:
    out = []
    for k, v in values.items():
        out.append(KeyValue(key=k, value=f"{v:.6g}" if isinstance(v, float) else str(v)))
    return out


def report_to_diagnostics(r: HealthReport) -> list[DiagnosticStatus]:
    """HealthReport -> diagnostics tasks (``name`` = the task; the node's diagnostic updater
    makes it ``health_monitor: <task>``): one per sensor (``gps``, hardware_id = the sensor)
    and per node (``node <name>``, hardware_id = the node), ``stability``, ``limit cycle``,
    ``rudder left|right`` and ``failsafe`` (rqt_robot_monitor / aggregator)."""
    out: list[DiagnosticStatus] = [_sensor_status(s) for s in r.sensors.values()]
    out.extend(_node_status(n) for n in r.nodes.values())
    if r.stability is not None:
        out.append(_stability_status(r, r.stability))
    if r.limit_cycle is not None:
        out.append(_limit_cycle_status(r.limit_cycle))
    out.extend(_rudder_status(rs) for rs in (r.rudders.left, r.rudders.right))
    out.append(_failsafe_status(r))
    return out


def _sensor_status(s: SensorStatus) -> DiagnosticStatus:
    faults = ", ".join(f.value for f in s.faults) or "ok"
    return DiagnosticStatus(
        level=_level(s.level),
        name=s.name,
        hardware_id=s.name,
        message=faults,
        values=_kv({**s.values, **{f"{k}_since": v for k, v in s.detected_at.items()}}),
    )


def _node_status(n: NodeStatus) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=_level(n.level),
        name=f"node {n.name}",
        hardware_id=n.name,
        message=n.state.value + (" (restart pending)" if n.restart_pending else ""),
        values=_kv(
            {
                "pid": n.pid if n.pid is not None else "",
                "proc_state": n.proc_state or "",
                "last_heartbeat_t": n.last_heartbeat_t,
                "last_seq": n.last_seq,
                "counter": n.counter,
                "restarts_requested": n.restarts_requested,
                "restarts_observed": n.restarts_observed,
                "failures": n.failures,
            }
        ),
    )


def _stability_status(r: HealthReport, st: StabilityStatus) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=_level(Level.WARN if r.unstable else Level.OK),
        name="stability",
        message=(
            f"unstable: {r.unstable_reason}"
            if r.unstable
            else "stable (residual held: surf riding)"
            if st.driven
            else "stable"
        ),
        values=_kv(
            {
                "e_si_rad_s": st.e_si,
                "bias_rad_s": st.bias,
                "mean_abs_rad_s": st.mean_abs,
                "n": st.n,
                "last_prediction_rad_s": st.last_prediction,
                "residual_unstable": st.unstable,
                "surge_residual_mps2": st.surge_residual,
                "driven": st.driven,
                "limit_cycle": bool(r.limit_cycle is not None and r.limit_cycle.active),
            }
        ),
    )


def _limit_cycle_status(lc: LimitCycleStatus) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=_level(Level.WARN if lc.active else Level.OK),
        name="limit cycle",
        message=lc.reason if lc.active else "no steering oscillation",
        values=_kv(
            {
                "since": lc.since,
                "rudder_half_cycles": lc.rudder_half_cycles,
                "yaw_half_cycles": lc.yaw_half_cycles,
                "rudder_amplitude_rad": lc.rudder_amplitude_rad,
                "yaw_amplitude_rad_s": lc.yaw_amplitude_rad_s,
                "period_s": lc.period_s,
                "correlation": lc.correlation,
            }
        ),
    )


def _rudder_status(rs: RudderStatus) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=_level(Level.WARN if rs.blocked else Level.OK),
        name=f"rudder {rs.side}",
        message=f"blocked at {math.degrees(rs.angle):.1f} deg" if rs.blocked else "ok",
        values=_kv(
            {
                "angle_rad": rs.angle,
                "since": rs.since,
                "tracking_error_rad": rs.tracking_error,
                "expected_rad": rs.expected,
            }
        ),
    )


def _failsafe_status(r: HealthReport) -> DiagnosticStatus:
    fs = r.failsafe
    level = (
        Level.OK
        if fs.mode == FailsafeMode.NORMAL
        else Level.ERROR
        if fs.mode == FailsafeMode.SAFE
        else Level.WARN
    )
    return DiagnosticStatus(
        level=_level(level),
        name="failsafe",
        message=f"{fs.mode.value}: {fs.reason}",
        values=_kv(
            {
                "since": fs.since,
                "flags": ",".join(fs.flags),
                "position_source": fs.position_source,
                "heading_source": fs.heading_source,
                "wind_source": fs.wind_source,
                "dead_reckoning_lat": r.dead_reckoning.lat,
                "dead_reckoning_lon": r.dead_reckoning.lon,
                "dead_reckoning_since_fix_s": r.dead_reckoning.since_fix_s,
            }
        ),
    )
