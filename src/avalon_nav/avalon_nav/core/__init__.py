"""Pure navigation cores (no rclpy, no messages). Local NED frame (x north, y east, m),
compass radians, true wind direction = where the wind comes FROM.

* :mod:`.mission`: mission YAML -> validated :class:`~.mission.Mission` (``MissionError``
  with a one-line message), ``Mission.to_local(frame)`` -> :class:`~.mission.LocalRoute`.
* :mod:`.skipper`: route -> current :class:`~.skipper.NavWaypoint`; reached inside the
  radius or past the line perpendicular to the leg; hold / loop / done; status with ETA.
* :mod:`.wind`: true wind from apparent wind + COG/SOG + heading, windowed circular mean.
* :mod:`.navigator`: heading command: direct, or beat/run at the polar VMG angles; layline
  and corridor tacks/jibes with hysteresis; in-irons recovery; hold; avoidance hand-over;
  ArduPilot-style baseline (``NavigatorParams.baseline()``).
* :mod:`.tracker`: AIS contacts by MMSI, plausibility filter with counters, static merge,
  dead reckoning, ITU-R M.1371 timeouts.
* :mod:`.avoidance`: vectorised velocity obstacles (thesis 5.3-5.4), COLREG situations,
  sailable evasive heading at polar speed, NP of fig. 38.
* :mod:`.encounter`: seeded encounter generator and kinematic Monte Carlo.
* :mod:`.kinematic`, :mod:`.legsim`: kinematic boat and closed-loop route sailing with any
  step function (``upwind_leg_vmg``, ``course_time_ratio``).
* :mod:`.sailing`: shared geometry (tack sign, points of sail, course time), ``PolarLike``,
  ``PolarCache``, ``AnalyticPolar`` (stand-in polar for tests and benchmarks).
"""
