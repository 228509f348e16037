"""The AIS report record shared by the AIS driver, the simulator's traffic and the
navigation's contact tracker (ITU-R M.1371 messages in SI units).

Units: degrees WGS84 for lat/lon, m/s, compass rad [0, 2pi) for course and heading, rad/s
(+ = turning to starboard) for rate of turn, metres for dimensions (from the GNSS antenna
to bow/stern/port/starboard). Unknown = NaN (numbers), ``""`` (text) or the ITU "not
available" integers (nav_status 15, ship_type 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: ITU "not defined" navigation status, used when a message carries none.
NAV_STATUS_UNDEFINED = 15
#: Message types sent by class B transponders; every other type is class A's.
CLASS_B_TYPES = frozenset({18, 19, 24})

_NAN = math.nan


def ais_class_of(msg_type: int) -> str:
    """``"B"`` for a class B message type (18, 19, 24), else ``"A"``."""
    return "B" if msg_type in CLASS_B_TYPES else "A"


@dataclass(frozen=True, slots=True)
class AisReport:
    """One AIS position or static report, received at ``stamp`` s.

    ``msg_type``: 1/2/3 class A position, 5 class A static, 18 class B position, 19 class B
    extended, 24 class B static (``part`` 0 = part A with the name, 1 = part B with type
    and size; -1 for other types). ``length_m`` = bow + stern, ``beam_m`` = port +
    starboard. ``position_accuracy``: True = high (DGNSS, < 10 m). ``own_ship``: from our
    own transponder (!AIVDO); ``channel`` the VHF channel ("A"/"B", "" when unknown).
    """

    mmsi: int
    msg_type: int
    stamp: float = _NAN
    lat_deg: float = _NAN
    lon_deg: float = _NAN
    sog_mps: float = _NAN
    cog_rad: float = _NAN
    heading_rad: float = _NAN
    rot_rad_s: float = _NAN
    nav_status: int = NAV_STATUS_UNDEFINED
    name: str = ""
    callsign: str = ""
    ship_type: int = 0
    dim_to_bow_m: float = _NAN
    dim_to_stern_m: float = _NAN
    dim_to_port_m: float = _NAN
    dim_to_starboard_m: float = _NAN
    length_m: float = _NAN
    beam_m: float = _NAN
    part: int = -1
    position_accuracy: bool = False
    own_ship: bool = False
    channel: str = ""

    @property
    def ais_class(self) -> str:
        """``"A"`` or ``"B"``, from the message type."""
        return ais_class_of(self.msg_type)

    @property
    def has_position(self) -> bool:
        """True when latitude and longitude are both available."""
        return not (math.isnan(self.lat_deg) or math.isnan(self.lon_deg))
