"""router: weather routing at sea, a thin shell around avalon_nav.core.passage.PassageRouter.

Subscribes: ``gps/fix`` (NavSatFix), ``mission/passage`` (avalon_msgs/Route, LATCHED: its
last mark is the destination, its radius the arrival circle). Publishes: ``mission/route``
(avalon_msgs/Route, LATCHED: the route the skipper sails, one mark per isochrone step) and
``router/status`` (avalon_msgs/RouterStatus, LATCHED: ETA, distance, cross-track, next
replan, reason of the last one). Service: ``router/load_forecast``
(avalon_msgs/LoadForecast: GRIB files; the router replans at once).

The forecast comes from ``forecast_files`` (GRIB 1/2, read through cfgrib/eccodes; a
run-time change loads the new files) or the service; the destination from the
``destination_*`` parameters or ``mission/passage``. Every ``check_period_s`` the router
looks at the last fix and replans when the boat is more than ``replan_offtrack_m`` from
the plan, ``replan_period_s`` after the last plan, or with a new forecast. Forecast times
are UTC: on the boat the clock is UTC; under sim time ``clock_epoch`` (ISO 8601) is the
UTC time of clock zero (the scenario's ``environment.start_time``).

Run: ``ros2 run avalon_nav router --ros-args -p forecast_files:="[gfs.grib2]"
-p destination_latitude:=47.7 -p destination_longitude:=-4.2``.
"""

from __future__ import annotations

import math
import threading
from datetime import datetime, timezone
from typing import Any

from sensor_msgs.msg import NavSatFix

from avalon_common.core.polar import PolarError, read_polar_csv
from avalon_common.core.weather import WeatherError, read_grib
from avalon_common.ros import conversions as conv
from avalon_common.ros.node import BOAT_PARAMS_FIXED, AvalonNode, PeriodicTick, declare_string_list, spin_node
from avalon_common.ros.qos import LATCHED, SENSOR
from avalon_msgs.msg import Route, RouterStatus
from avalon_msgs.srv import LoadForecast

from ..core.passage import Destination, PassageConfig, PassageRouter
from ..core.replan import ReplanPolicy
from ..core.routing import RouteOptions, RoutingError
from .convert import mission_to_route_msg, router_status_to_msg
from .skipper import load_polar_param

NAN = math.nan


def epoch_seconds(text: str) -> float:
    """POSIX seconds of an ISO 8601 time (UTC when no zone); '' = 0 (the clock is UTC)."""
    if not text:
        return 0.0
    t = datetime.fromisoformat(text)
    return (t if t.tzinfo is not None else t.replace(tzinfo=timezone.utc)).timestamp()


#: Parameters the router applies at run time (the others are read-only).
LIVE_PARAMETERS = (
    "forecast_files",
    "persist",
    "destination_latitude",
    "destination_longitude",
    "destination_radius_m",
    "destination_name",
    "replan_offtrack_m",
    "replan_period_s",
)


class RouterNode(AvalonNode):
    """See the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("router", **kwargs)
        d = self.declare
        files = declare_string_list(
            self, "forecast_files", [], "GRIB 1/2 forecast files (run-time change = load them)"
        )
        self.persist = d("persist", False, "hold a single-step forecast constant in time")
        self.dest_params = (
            d("destination_latitude", NAN, "deg WGS84 of the destination (NaN = from mission/passage)"),
            d("destination_longitude", NAN, "deg WGS84 of the destination (NaN = from mission/passage)"),
            d("destination_radius_m", 200.0, "m, arrival circle of the destination", (1.0, 100000.0)),
            d("destination_name", "destination", "name of the destination mark"),
        )
        offtrack = d("replan_offtrack_m", 2000.0, "m off the planned track that replans", (50.0, 1e6))
        period = d("replan_period_s", 21600.0, "s between periodic replans", (60.0, 7 * 86400.0))
        ro = "the router's isochrone set-up is built when the node starts"
        step = d("step_s", 3600.0, "s, isochrone time step", (60.0, 6 * 3600.0), read_only=ro)
        heading = d("heading_step_deg", 5.0, "deg, heading resolution", (0.5, 45.0), read_only=ro)
        tack = d("tack_penalty_s", 60.0, "s lost per tack or gybe", (0.0, 3600.0), read_only=ro)
        factor = d(
            "speed_factor",
            [1.0],
            "the polar's speeds are multiplied by this (one value, or one per speed_factor_twa_deg)",
            read_only=ro,
        )
        factor_twa = d(
            "speed_factor_twa_deg",
            [90.0],
            "deg |TWA| of the speed_factor values (linear between, held beyond; unused for one value)",
            read_only=ro,
        )
        max_tws = d(
            "max_tws_mps", 25.0, "m/s, strongest true wind routed through", (1.0, 100.0), read_only=ro
        )
        clearance = d(
            "clearance_m", 1000.0, "m, closest a leg may come to land", (0.0, 50000.0), read_only=ro
        )
        radius = d("waypoint_radius_m", 300.0, "m, radius of the route's marks", (1.0, 50000.0), read_only=ro)
        self.check_s = d(
            "check_period_s",
            10.0,
            "s between looks at the boat's position",
            (0.1, 3600.0),
            read_only="the position check's timer is made at start-up",
        )
        self.epoch = epoch_seconds(
            d(
                "clock_epoch",
                "",
                "ISO 8601 UTC of clock zero ('' = clock is UTC)",
                read_only="the clock's epoch is fixed at start-up",
            )
        )
        boat = d(
            "boat_params",
            "",
            "boat parameter YAML for the polar ('' = defaults)",
            read_only=BOAT_PARAMS_FIXED,
        )
        polar_file = d(
            "polar_file",
            "",
            "polar CSV (qtVlm layout, e.g. from avalon polar --from-log) to plan with ('' = the model's)",
            read_only=ro,
        )
        try:
            config = PassageConfig(
                options=RouteOptions(
                    step_s=step,
                    heading_step_deg=heading,
                    tack_penalty_s=tack,
                    gybe_penalty_s=tack,
                    max_tws_mps=max_tws,
                    speed_factor=tuple(float(f) for f in factor),
                    speed_factor_twa_deg=tuple(float(a) for a in factor_twa) if len(factor) > 1 else (),
                ),
                clearance_m=clearance,
                waypoint_radius_m=radius,
                policy=ReplanPolicy(offtrack, period),
            )
            model = load_polar_param(boat)
            polar = read_polar_csv(polar_file, fallback=model) if polar_file else model
        except (RoutingError, PolarError) as exc:
            raise ValueError(str(exc)) from None
        self.router = PassageRouter(polar, config)
        self.forecast = ""
        self.fix: tuple[float, float] | None = None
        self._lock = threading.Lock()  # the router core: the worker thread plans, callbacks read and load
        self._worker: threading.Thread | None = None
        self.route_pub = self.create_publisher(Route, "mission/route", LATCHED)
        self.status_pub = self.create_publisher(RouterStatus, "router/status", LATCHED)
        self.create_subscription(NavSatFix, "gps/fix", self._on_fix, SENSOR)
        self.create_subscription(Route, "mission/passage", self._on_passage, LATCHED)
        self.create_service(LoadForecast, "router/load_forecast", self._on_load)
        self._apply_destination()
        names = [f for f in files if f]
        if names:
            ok, text = self._load(names, self.persist)
            if not ok:
                raise ValueError(text)
        self.on_parameters(self._apply_parameters, LIVE_PARAMETERS)
        self.tick = PeriodicTick(self, 1.0 / self.check_s, self._check)
        self._publish_status(self._clock_s())

    # ------------------------------------------------------------------ inputs
    def _clock_s(self) -> float:
        """The node's clock, s (sim time, or POSIX on the boat)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def _apply_destination(self) -> None:
        lat, lon, radius, name = self.dest_params
        if math.isfinite(lat) and math.isfinite(lon):
            self.router.set_destination(Destination(lat, lon, radius, name))

    def _apply_parameters(self, changed: dict) -> None:
        """Check a run-time change (policy, destination, forecast) in the core, then apply it;
        a ValueError refuses the set with the reason."""
        policy = self.router.replanner.policy
        if "replan_offtrack_m" in changed or "replan_period_s" in changed:
            try:
                policy = ReplanPolicy(
                    float(changed.get("replan_offtrack_m", policy.offtrack_m)),
                    float(changed.get("replan_period_s", policy.period_s)),
                )
            except RoutingError as exc:
                raise ValueError(str(exc)) from None
        keys = ("destination_latitude", "destination_longitude", "destination_radius_m", "destination_name")
        dest = tuple(changed.get(k, v) for k, v in zip(keys, self.dest_params, strict=True))
        if any(k in changed for k in keys) and math.isfinite(dest[0]) and math.isfinite(dest[1]):
            try:
                Destination(float(dest[0]), float(dest[1]), float(dest[2]), str(dest[3]))
            except RoutingError as exc:
                raise ValueError(str(exc)) from None
        persist = bool(changed.get("persist", self.persist))
        names = [f for f in changed.get("forecast_files", []) if f]
        if names:
            ok, text = self._load(names, persist)
            if not ok:
                raise ValueError(text)
        self.router.replanner.policy = policy
        self.persist = persist
        if dest != self.dest_params:
            self.dest_params = dest
            self._apply_destination()
        self._publish_status(self._clock_s())

    def _load(self, files: list[str], persist: bool) -> tuple[bool, str]:
        try:
            fld = read_grib(files, persist=persist)
        except WeatherError as exc:
            self.router.message = f"forecast not loaded: {exc}"
            self.get_logger().error(self.router.message)
            return False, self.router.message
        with self._lock:
            self.router.load_forecast(fld)
        self.forecast = fld.describe()
        self.get_logger().info(f"forecast: {self.forecast}")
        return True, self.forecast

    def _on_load(self, req: LoadForecast.Request, resp: LoadForecast.Response) -> LoadForecast.Response:
        names = [f for f in req.files if f]
        if not names:
            resp.success, resp.message = False, "no GRIB file given"
        else:
            resp.success, resp.message = self._load(names, bool(req.persist))
        if resp.success:
            self._check(self._clock_s())
        return resp

    def _on_passage(self, msg: Route) -> None:
        if not msg.waypoints:
            self.router.message = "mission/passage without marks ignored"
            return
        w = msg.waypoints[-1]
        try:
            self.router.set_destination(
                Destination(w.latitude, w.longitude, w.radius, w.name or "destination")
            )
        except RoutingError as exc:
            self.router.message = f"destination rejected: {exc}"
        self._publish_status(self._clock_s())

    def _on_fix(self, msg: NavSatFix) -> None:
        self.fix = conv.navsatfix_to_latlon(msg)

    # ------------------------------------------------------------------ the plan
    def _check(self, t_clock: float) -> None:
        """Look at the boat; a due plan is computed on a worker thread (seconds for a long
        passage) so the executor keeps the heartbeat and the other callbacks going."""
        if self._worker is not None and self._worker.is_alive():
            return
        if self.fix is None:
            self._publish_status(t_clock)  # every tick answers, also a lockstep simulator waiting for it
            return
        self._worker = threading.Thread(target=self._plan, args=(t_clock, self.fix), daemon=True)
        self._worker.start()

    def _plan(self, t_clock: float, fix: tuple[float, float]) -> None:
        with self._lock:
            plan = self.router.update(self.epoch + t_clock, *fix)
        if plan is not None:
            self.route_pub.publish(mission_to_route_msg(plan.mission, conv.to_stamp(t_clock)))
            r = plan.route
            self.get_logger().info(
                f"route ({plan.reason}): {len(r.waypoints)} points, {r.distance_m / 1852.0:.1f} NM, "
                f"ETA {r.eta_s / 3600.0:.2f} h"
            )
        elif self.router.message:
            self.get_logger().warning(self.router.message, throttle_duration_sec=60.0)
        self._publish_status(t_clock)

    def _publish_status(self, t_clock: float) -> None:
        t = self.epoch + t_clock
        lat, lon = self.fix if self.fix is not None else (NAN, NAN)
        with self._lock:
            st = self.router.status(t, lat, lon)
            arrived = self.fix is not None and self.router.arrived(lat, lon)
            msg = router_status_to_msg(self.router, st, arrived, self.forecast, conv.to_stamp(t_clock))
        self.status_pub.publish(msg)


def main(args: list[str] | None = None) -> None:
    """Console entry point ``router``."""
    raise SystemExit(spin_node(RouterNode, args))


if __name__ == "__main__":
    main()
