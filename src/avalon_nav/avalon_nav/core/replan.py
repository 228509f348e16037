"""When to replan a weather route at sea, and where the boat stands on the current plan.

The router replans when a new forecast is loaded, when the boat is more than
``offtrack_m`` from the planned track, and every ``period_s``. Distances to the track are
measured in the local tangent plane at the boat (``avalon_common.core.geodesy.LocalFrame``),
exact enough for the few kilometres that matter here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avalon_common.core.geodesy import LocalFrame

from .routing import Route, RoutingError


@dataclass(frozen=True)
class ReplanPolicy:
    """``offtrack_m``: replan beyond this distance from the track; ``period_s``: at least
    this often (s of the clock the caller uses)."""

    offtrack_m: float = 2000.0
    period_s: float = 6 * 3600.0

    def __post_init__(self) -> None:
        if not (self.offtrack_m > 0.0 and self.period_s > 0.0):
            raise RoutingError("replan offtrack_m and period_s must be > 0")


@dataclass(frozen=True)
class PlanStatus:
    """The boat against the plan: ``cross_track_m`` from the track, ``remaining_m`` along it
    to the destination, ``eta_s`` (POSIX s) at the destination by the plan's timing from the
    boat's projection on the track, ``next_replan_s`` (POSIX s), ``last_reason``."""

    cross_track_m: float
    remaining_m: float
    eta_s: float
    next_replan_s: float
    last_reason: str


class Replanner:
    """Tracks the current plan and says when and why to replan."""

    def __init__(self, policy: ReplanPolicy | None = None) -> None:
        self.policy = policy or ReplanPolicy()
        self.route: Route | None = None
        self.planned_at_s = -math.inf
        self.last_reason = ""
        self._new_forecast = False

    def forecast_loaded(self) -> None:
        """A new forecast arrived: the next :meth:`due` asks for a replan."""
        self._new_forecast = True

    def due(self, t_s: float, lat_deg: float, lon_deg: float) -> str | None:
        """The reason to replan now (``"first plan"``, ``"new forecast"``, ``"off track ..."``,
        ``"period"``), or None."""
        if self.route is None:  # after a failed first plan, again with a new forecast or a period on
            retry = self._new_forecast or t_s - self.planned_at_s >= self.policy.period_s
            return "first plan" if retry else None
        if self._new_forecast:
            return "new forecast"
        xt = self.locate(lat_deg, lon_deg)[0]
        if xt > self.policy.offtrack_m:
            return f"off track {xt / 1000.0:.1f} km"
        if t_s - self.planned_at_s >= self.policy.period_s:
            return "period"
        return None

    def planned(self, route: Route, t_s: float, reason: str) -> None:
        """Record a new plan computed at ``t_s`` for ``reason``."""
        self.route, self.planned_at_s, self.last_reason = route, float(t_s), reason
        self._new_forecast = False

    def failed(self, t_s: float) -> None:
        """Routing at ``t_s`` failed: the previous plan stays, the next try is a period later."""
        self.planned_at_s = float(t_s)
        self._new_forecast = False

    def locate(self, lat_deg: float, lon_deg: float) -> tuple[float, float, float]:
        """(cross-track m, remaining m along the track, plan time s after its start at the
        projection) of a position against the current plan."""
        if self.route is None or len(self.route.waypoints) < 2:
            raise RoutingError("no plan to locate against")
        frame = LocalFrame(lat_deg, lon_deg)
        w = self.route.waypoints
        xy = np.array([frame.to_ned(p.lat_deg, p.lon_deg) for p in w])
        eta = np.array([p.eta_s for p in w])
        a, b = xy[:-1], xy[1:]
        ab = b - a
        len2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
        f = np.clip(-np.sum(a * ab, axis=1) / len2, 0.0, 1.0)  # projection of the boat (origin)
        foot = a + f[:, None] * ab
        dist = np.hypot(foot[:, 0], foot[:, 1])
        k = int(np.argmin(dist))
        seg = np.sqrt(len2)
        remaining = float((1.0 - f[k]) * seg[k] + np.sum(seg[k + 1 :]))
        t_plan = float(eta[k] + f[k] * (eta[k + 1] - eta[k]))
        return float(dist[k]), remaining, t_plan

    def status(self, t_s: float, lat_deg: float, lon_deg: float) -> PlanStatus:
        """Where the boat stands on the plan at ``t_s`` (see :class:`PlanStatus`)."""
        if self.route is None:
            return PlanStatus(math.nan, math.nan, math.nan, t_s, self.last_reason)
        xt, rem, t_plan = self.locate(lat_deg, lon_deg)
        eta = t_s + (self.route.eta_s - t_plan)
        return PlanStatus(xt, rem, eta, self.planned_at_s + self.policy.period_s, self.last_reason)
