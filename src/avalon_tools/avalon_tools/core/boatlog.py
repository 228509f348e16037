"""The boat's own sensor and actuator topics of a bag as numpy series (rosbags, no rclpy).

What system identification and the measured polar read: ``imu/data`` (heading, roll and yaw
rate in the thesis convention, from the ENU/FLU message as ``avalon_common.ros.conversions``
writes it), ``gps/vel`` (ENU twist -> NED velocity over ground), ``wind/apparent``,
``actuators/state`` (measured servo angles) and ``control/actuators`` (the commands, used
where the measured angles are missing). Times are the header stamps in seconds (sim time in
a simulation). Any namespace prefix is accepted (the topic's tail is matched).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

from avalon_common.core.frames import enu_yaw_to_compass, rpy_from_quaternion
from avalon_common.core.typestore import TypeRegistry

from .bagdata import Series, _default_store, _stamp_s
from .bagio import BagError, open_reader

TOPICS = ("imu/data", "gps/vel", "wind/apparent", "actuators/state", "control/actuators")


@dataclass
class BoatLog:
    """Series of one bag; a topic the bag lacks is None.

    imu: heading (compass rad), roll (rad, + starboard down), pitch (rad, + bow up; the
    FLU message's pitch is + bow down), yaw_rate (rad/s, + to starboard); vel: vel_north,
    vel_east (m/s over ground); wind: angle (rad off the bow, + from starboard), speed
    (m/s), apparent only; act: rudder_left, rudder_right, sail (rad, measured, NaN
    unknown); cmd: the commanded angles (rad).
    """

    bag: Path
    imu: Series | None = None
    vel: Series | None = None
    wind: Series | None = None
    act: Series | None = None
    cmd: Series | None = None


def _match(topic: str) -> str | None:
    rel = topic.lstrip("/")
    for key in TOPICS:
        if rel == key or rel.endswith("/" + key):
            return key
    return None


def _imu_row(m: Any) -> dict[str, float]:
    o = m.orientation
    try:
        roll, pitch, yaw = rpy_from_quaternion(o.x, o.y, o.z, o.w)
        heading = enu_yaw_to_compass(yaw)
    except ValueError:  # zero quaternion: orientation unknown
        roll, pitch, heading = math.nan, math.nan, math.nan
    return {"heading": heading, "roll": roll, "pitch": -pitch, "yaw_rate": -float(m.angular_velocity.z)}


def _vel_row(m: Any) -> dict[str, float]:
    return {"vel_north": float(m.twist.linear.y), "vel_east": float(m.twist.linear.x)}


def _wind_row(m: Any) -> dict[str, float] | None:
    if int(m.reference) != 0:  # only the apparent wind is a measurement
        return None
    return {"angle": float(m.angle), "speed": float(m.speed)}


def _act_row(m: Any) -> dict[str, float]:
    return {"rudder_left": float(m.rudder_left), "rudder_right": float(m.rudder_right), "sail": float(m.sail)}


_ROWS = {
    "imu/data": _imu_row,
    "gps/vel": _vel_row,
    "wind/apparent": _wind_row,
    "actuators/state": _act_row,
    "control/actuators": _act_row,
}


def read_boat_log(path: str | os.PathLike[str], registry: TypeRegistry | None = None) -> BoatLog:
    """Read the boat topics of a bag. BagError for a missing, foreign or unfinished bag."""
    bag = Path(path)
    open_reader(bag).close()  # one clear error for bad paths and unfinished bags
    store = registry.jazzy if registry is not None else _default_store()
    rows: dict[str, list[tuple[float, dict[str, float]]]] = {k: [] for k in TOPICS}
    try:
        with AnyReader([bag], default_typestore=store) as reader:
            conns = [c for c in reader.connections if _match(c.topic) is not None]
            for conn, ts, data in reader.messages(connections=conns):
                key = _match(conn.topic)
                assert key is not None
                msg = reader.deserialize(data, conn.msgtype)
                row = _ROWS[key](msg)
                if row is not None:
                    st = _stamp_s(msg)
                    rows[key].append((st if st else ts * 1e-9, row))
    except Exception as exc:  # rosbags raises several types for corrupt data
        if isinstance(exc, BagError):
            raise
        raise BagError(f"cannot read bag '{bag}': {exc}") from None
    series = {k: _to_series(v) for k, v in rows.items()}
    return BoatLog(
        bag,
        series["imu/data"],
        series["gps/vel"],
        series["wind/apparent"],
        series["actuators/state"],
        series["control/actuators"],
    )


def _to_series(rows: list[tuple[float, dict[str, float]]]) -> Series | None:
    if not rows:
        return None
    rows.sort(key=lambda r: r[0])
    t = np.array([r[0] for r in rows], dtype=float)
    keys = rows[0][1].keys()
    return Series(t, {k: np.array([r[1][k] for r in rows], dtype=float) for k in keys})
