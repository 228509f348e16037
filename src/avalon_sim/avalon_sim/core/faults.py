"""Fault injection (thesis ch. 4.4): sensor signal faults, a blocked rudder, a killed node.

Faults come from the scenario (given start times) or at run time through
:meth:`FaultManager.inject` (what the ROS node's ``sim/inject_fault`` service calls). A
fault is active for ``start <= t < start + duration`` (``duration`` = inf: until the end).

Sensor faults act on the samples a sensor emits (targets ``gps`` = fix and velocity,
``gps_fix``, ``gps_vel``, ``imu``, ``wind``, ``actuators`` = the angle feedback, ``ais``):

``freeze``
    every sample repeats the signal values of the last sample emitted before the fault
    (only the stamp advances): "the signal remains at the last measured state".
``random_walk``
    a random-walk offset is added, growing by a large step at every sample ("wild points
    in an unexpected direction"). The 1-sigma step per sample defaults to GPS position
    10 m, velocity 0.5 m/s, angles 0.2 rad, yaw rate 0.05 rad/s, acceleration 0.5 m/s^2,
    wind speed 1 m/s; params ``scale`` multiplies these, or ``step`` replaces them with one
    value in each field's own unit (m, m/s, rad, rad/s, m/s^2).
``zero``
    all signal values are exactly 0 (GPS lat = lon = 0).
``dropout``
    no samples at all.

Sensor-fault params may hold ``fields``: a sequence of sample field names to restrict the
fault to (e.g. ``("heading",)`` on the IMU); the default is every signal field.

``rudder_blocked`` (target ``rudder_left`` / ``rudder_right``) pins that rudder at params
``angle`` (rad; default: wherever it is when the fault starts), e.g. by a fisher net; the
actuator feedback shows the stuck angle while the command keeps moving.

``node_kill`` (target = node name) cannot be done by the pure simulator: it only produces a
:class:`FaultEvent` that the ROS simulator node / launcher acts upon.

Every fault produces a ``FaultEvent`` when it starts and (unless permanent or node_kill)
when it ends.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from avalon_common.core.angles import wrap_2pi, wrap_pi
from avalon_common.core.geodesy import WGS84, metres_per_radian

from ._rng import NormalBuffer
from .errors import FaultError
from .samples import (
    ActuatorStateSample,
    AisReport,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    SensorEvent,
    WindSample,
)

SENSOR_KINDS = ("freeze", "random_walk", "zero", "dropout")
FAULT_KINDS = SENSOR_KINDS + ("rudder_blocked", "node_kill")
SENSOR_TARGETS: dict[str, tuple[type, ...]] = {
    "gps": (GpsFix, GpsVel),
    "gps_fix": (GpsFix,),
    "gps_vel": (GpsVel,),
    "imu": (ImuSample,),
    "wind": (WindSample,),
    "actuators": (ActuatorStateSample,),
    "ais": (AisReport,),
}
RUDDER_TARGETS = ("rudder_left", "rudder_right")

# signal fields per sample type, with the default random-walk step per sample
_SIGNALS: dict[type, dict[str, float]] = {
    GpsFix: {"lat": 10.0, "lon": 10.0},  # metres, converted to degrees
    GpsVel: {"vel_north": 0.5, "vel_east": 0.5},
    ImuSample: {
        "heading": 0.2,
        "roll": 0.2,
        "pitch": 0.2,
        "yaw_rate": 0.05,
        "accel_x": 0.5,
        "accel_y": 0.5,
        "accel_z": 0.5,
    },
    WindSample: {"angle": 0.2, "speed": 1.0},
    ActuatorStateSample: {"rudder_left": 0.2, "rudder_right": 0.2, "sail": 0.2},
    AisReport: {},
}
_PARAMS: dict[str, tuple[str, ...]] = {
    "freeze": ("fields",),
    "random_walk": ("fields", "scale", "step"),
    "zero": ("fields",),
    "dropout": (),
    "rudder_blocked": ("angle",),
    "node_kill": (),
}


@dataclass(frozen=True)
class FaultSpec:
    """One fault: ``kind`` (see module doc), ``target``, ``start`` s, ``duration`` s
    (inf = permanent), ``params`` (SI units)."""

    kind: str
    target: str
    start: float
    duration: float = math.inf
    params: Mapping[str, Any] = field(default_factory=dict)


def validate_fault(spec: FaultSpec) -> FaultSpec:
    """Check ``spec``; returns it with params copied. Raises :class:`FaultError`."""
    if spec.kind not in FAULT_KINDS:
        raise FaultError(
            f"unknown fault kind {spec.kind!r} (expected one of {', '.join(FAULT_KINDS)})", "kind"
        )
    if spec.kind in SENSOR_KINDS:
        if spec.target not in SENSOR_TARGETS:
            raise FaultError(
                f"fault {spec.kind}: unknown sensor target {spec.target!r} "
                f"(expected one of {', '.join(SENSOR_TARGETS)})",
                "target",
            )
        if spec.target == "ais" and spec.kind != "dropout":
            raise FaultError(f"fault {spec.kind}: target 'ais' only supports dropout", "target")
    elif spec.kind == "rudder_blocked":
        if spec.target not in RUDDER_TARGETS:
            raise FaultError(
                f"fault rudder_blocked: target must be rudder_left or rudder_right, got {spec.target!r}",
                "target",
            )
    elif not (isinstance(spec.target, str) and spec.target):
        raise FaultError("fault node_kill: target must be a node name", "target")
    if (
        isinstance(spec.start, bool)
        or not isinstance(spec.start, (int, float))
        or not math.isfinite(spec.start)
        or spec.start < 0.0
    ):
        raise FaultError(
            f"fault {spec.kind}: start must be a finite time >= 0 s, got {spec.start!r}", "start"
        )
    if (
        isinstance(spec.duration, bool)
        or not isinstance(spec.duration, (int, float))
        or not spec.duration > 0.0
    ):
        raise FaultError(
            f"fault {spec.kind}: duration must be > 0 s (inf = permanent), got {spec.duration!r}", "duration"
        )
    params = dict(spec.params or {})
    for k in params:
        if k not in _PARAMS[spec.kind]:
            allowed = ", ".join(_PARAMS[spec.kind]) or "none"
            raise FaultError(f"fault {spec.kind}: unknown param {k!r} (allowed: {allowed})", f"params.{k}")
    if "fields" in params:
        fields = params["fields"]
        if isinstance(fields, str) or not isinstance(fields, Sequence):
            raise FaultError(
                f"fault {spec.kind}: param fields must be a list of field names", "params.fields"
            )
        known = set().union(*(_SIGNALS[c] for c in SENSOR_TARGETS[spec.target]))
        bad = [f for f in fields if f not in known]
        if bad:
            raise FaultError(
                f"fault {spec.kind} on {spec.target}: unknown field {bad[0]!r} "
                f"(known: {', '.join(sorted(known))})",
                "params.fields",
            )
        params["fields"] = tuple(fields)
    for k in ("scale", "angle", "step"):
        if k in params and not (isinstance(params[k], (int, float)) and math.isfinite(params[k])):
            raise FaultError(
                f"fault {spec.kind}: param {k} must be a finite number, got {params[k]!r}", f"params.{k}"
            )
    return dataclasses.replace(spec, params=params)


class _Active:
    """Run-time state of one fault."""

    __slots__ = ("fid", "spec", "started", "ended", "frozen", "offsets", "angle")

    def __init__(self, fid: int, spec: FaultSpec) -> None:
        self.fid = fid
        self.spec = spec
        self.started = False
        self.ended = False
        self.frozen: dict[type, SensorEvent] = {}
        self.offsets: dict[type, dict[str, float]] = {}
        self.angle = math.nan

    def active(self, t: float) -> bool:
        s = self.spec
        return s.start <= t + 1e-9 and t + 1e-9 < s.start + s.duration


class FaultManager:
    """Schedules faults, applies sensor faults to samples and reports blocked rudders."""

    def __init__(self, specs: Sequence[FaultSpec], rng: np.random.Generator) -> None:
        self._z = NormalBuffer(rng)
        self._faults: list[_Active] = []
        self._next_id = 1
        self._last: dict[type, SensorEvent] = {}  # last emitted sample per type
        self._next_change = math.inf
        for s in specs:
            self.inject(s.kind, s.target, s.start, s.duration, s.params)

    def inject(
        self,
        kind: str,
        target: str,
        start: float,
        duration: float = math.inf,
        params: Mapping[str, Any] | None = None,
    ) -> int:
        """Add a fault (SI params, see module doc); returns its id. Raises FaultError."""
        spec = validate_fault(FaultSpec(kind, target, start, duration, dict(params or {})))
        fid = self._next_id
        self._next_id += 1
        self._faults.append(_Active(fid, spec))
        self._refresh()
        return fid

    def clear(self, fault_id: int, t: float) -> None:
        """End fault ``fault_id`` at time ``t`` s (its "end" event follows at the next
        update); a fault that has not started yet is removed. Raises FaultError if unknown."""
        for i, f in enumerate(self._faults):
            if f.fid == fault_id:
                if not f.started and t < f.spec.start:
                    del self._faults[i]
                else:
                    f.spec = dataclasses.replace(f.spec, duration=max(t - f.spec.start, 1e-12))
                self._refresh()
                return
        raise FaultError(f"no fault with id {fault_id}")

    def clear_target(self, target: str, t: float) -> list[int]:
        """End every fault on ``target`` ("" = all faults) at ``t`` s; returns their ids."""
        ids = [f.fid for f in self._faults if (not target or f.spec.target == target) and not f.ended]
        for fid in ids:
            self.clear(fid, t)
        return ids

    def specs(self) -> list[tuple[int, FaultSpec]]:
        """All faults with their ids."""
        return [(f.fid, f.spec) for f in self._faults]

    def active(self, t: float) -> list[tuple[int, FaultSpec]]:
        """The faults active at ``t`` s."""
        return [(f.fid, f.spec) for f in self._faults if f.active(t)]

    def update(self, t: float, rudder_angles: Mapping[str, float]) -> list[FaultEvent]:
        """Start/end faults at time ``t`` s; returns their events. ``rudder_angles`` gives
        the current actual angle per rudder, where an angle-less block pins it."""
        events: list[FaultEvent] = []
        for f in self._faults:
            if not f.started and f.active(t):
                f.started = True
                if f.spec.kind == "rudder_blocked":
                    f.angle = float(f.spec.params.get("angle", rudder_angles[f.spec.target]))
                params = dict(f.spec.params)
                if f.spec.kind == "rudder_blocked":
                    params["angle"] = f.angle
                events.append(
                    FaultEvent(t, f.fid, f.spec.kind, f.spec.target, "start", tuple(sorted(params.items())))
                )
                if f.spec.kind == "node_kill":
                    f.ended = True
            if f.started and not f.ended and not f.active(t):
                f.ended = True
                events.append(FaultEvent(t, f.fid, f.spec.kind, f.spec.target, "end"))
        self._refresh()
        return events

    def blocked(self, t: float) -> dict[str, float]:
        """Rudders blocked at ``t`` s -> their pinned angle (rad)."""
        return {
            f.spec.target: f.angle
            for f in self._faults
            if f.spec.kind == "rudder_blocked" and f.started and f.active(t)
        }

    @property
    def next_change(self) -> float:
        """Earliest time (s) a fault starts or ends (inf = none pending): callers need to
        :meth:`update` only once the time reaches it."""
        return self._next_change

    def _refresh(self) -> None:
        nxt = math.inf
        for f in self._faults:
            if not f.started:
                nxt = min(nxt, f.spec.start)
            elif not f.ended:
                nxt = min(nxt, f.spec.start + f.spec.duration)
        self._next_change = nxt

    def apply(self, sample: SensorEvent) -> SensorEvent | None:
        """The sample as the faulted sensor emits it at ``sample.stamp`` (None = dropped)."""
        t = sample.stamp
        cls = type(sample)
        out: SensorEvent = sample
        for f in self._faults:
            k = f.spec.kind
            if k not in SENSOR_KINDS or cls not in SENSOR_TARGETS[f.spec.target] or not f.active(t):
                continue
            if k == "dropout":
                return None
            fields = f.spec.params.get("fields") or tuple(_SIGNALS[cls])
            fields = [n for n in fields if n in _SIGNALS[cls]]
            if k == "zero":
                out = _replace(out, {n: 0.0 for n in fields})
            elif k == "freeze":
                ref = f.frozen.get(cls)
                if ref is None:
                    ref = self._last.get(cls, out)
                    f.frozen[cls] = ref
                out = _replace(out, {n: getattr(ref, n) for n in fields})
            else:  # random_walk
                off = f.offsets.setdefault(cls, {n: 0.0 for n in fields})
                scale = float(f.spec.params.get("scale", 1.0))
                step = f.spec.params.get("step")
                for n in fields:
                    sd = float(step) if step is not None else scale * _SIGNALS[cls][n]
                    off[n] += sd * self._z.next()
                out = _offset(out, off)
        self._last[cls] = out
        return out


_Event = TypeVar("_Event", bound=SensorEvent)


def _replace(sample: _Event, values: dict[str, float]) -> _Event:
    # the field names come from the fault spec at run time; mypy checks replace() per field
    s = dataclasses.replace(sample, **values)  # type: ignore[arg-type]
    if isinstance(s, GpsVel) and ("vel_north" in values or "vel_east" in values):
        if s.vel_north == 0.0 and s.vel_east == 0.0:
            s = dataclasses.replace(s, sog=0.0, cog=0.0)
        else:
            s = dataclasses.replace(
                s, sog=math.hypot(s.vel_north, s.vel_east), cog=wrap_2pi(math.atan2(s.vel_east, s.vel_north))
            )
    return s


def _offset(sample: SensorEvent, off: dict[str, float]) -> SensorEvent:
    vals: dict[str, float] = {}
    if isinstance(sample, GpsFix):
        north_m_per_rad, east_m_per_rad = metres_per_radian(sample.lat)
        lat = sample.lat + math.degrees(off.get("lat", 0.0) / north_m_per_rad)
        lon = sample.lon + math.degrees(off.get("lon", 0.0) / max(east_m_per_rad, 1e-6 * WGS84.a_m))
        vals = {"lat": max(-90.0, min(90.0, lat)), "lon": (lon + 180.0) % 360.0 - 180.0}
    else:
        for n, d in off.items():
            vals[n] = getattr(sample, n) + d
        if "heading" in vals:
            vals["heading"] = wrap_2pi(vals["heading"])
        if isinstance(sample, WindSample):
            if "angle" in vals:
                vals["angle"] = wrap_pi(vals["angle"])
            if "speed" in vals:
                vals["speed"] = abs(vals["speed"])
    return _replace(sample, vals)
