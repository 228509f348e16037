"""Exceptions of the simulator core; all derive from :class:`SimError` (a ValueError)."""

from __future__ import annotations


class SimError(ValueError):
    """Base class: bad input to the simulator core, with a one-line message."""


class ScenarioError(SimError):
    """A scenario file or dict is invalid; the message names the offending key."""


class EnvironmentConfigError(SimError):
    """Invalid environment configuration, or the environment was queried back in time."""


class SensorConfigError(SimError):
    """Invalid sensor or servo configuration."""


class TrafficError(SimError):
    """Invalid AIS traffic ship definition."""


class FaultError(SimError):
    """Invalid fault kind, target, timing or parameters; ``key`` names the bad field
    ("kind", "target", "start", "duration", "params.<name>") when known."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key
