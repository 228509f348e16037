"""Small pieces every Avalon node uses: parameters with descriptors, heartbeat, main()."""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, TypeVar

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    ParameterValue,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from avalon_msgs.msg import Heartbeat

from ..core.lockstep import GridTicker, InputGate
from .diagnostics import DiagnosticUpdater
from .qos import CLOCK, COMMAND, COMMAND_DURABLE

HEARTBEAT_PERIOD_S = 0.5  # every node heartbeats at 2 Hz (docs/architecture.md)


#: Parameters rclpy declares on every node itself.
RCLPY_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
#: Why use_sim_time cannot change on a running Avalon node.
USE_SIM_TIME_FIXED = (
    "the node's timers and tick sources (wall timer or /clock) are chosen at start-up; "
    "give use_sim_time with --ros-args -p use_sim_time:=true"
)
#: How a read-only parameter's description gives its reason: "... (read-only: reason)".
READ_ONLY_MARK = " (read-only: "
#: Read-only reasons several nodes share.
BOAT_PARAMS_FIXED = "the boat model is loaded at start-up"
ORIGIN_FIXED = "the map origin is fixed at start-up"


def read_only_reason(description: str) -> str:
    """The reason a read-only parameter gives (the description's "(read-only: ...)" part)."""
    i = description.rfind(READ_ONLY_MARK)
    return description[i + len(READ_ONLY_MARK) : -1] if i >= 0 and description.endswith(")") else ""


def declare(
    node: Node,
    name: str,
    default: Any,
    description: str,
    value_range: tuple[float, float] | None = None,
    step: float = 0.0,
    read_only: bool | str = False,
) -> Any:
    """Declare a parameter with a descriptor (description, and range for numbers); return its value.

    ``value_range`` is (min, max) inclusive; for ints an IntegerRange is used. ``read_only``
    as a string is the reason the value cannot change on a running node: it is appended to
    the description as "(read-only: reason)" and a set is refused with it. A float
    parameter also takes an integer override (``-p gain:=1``), as a float.
    """
    if isinstance(read_only, str) and read_only:
        description = f"{description}{READ_ONLY_MARK}{read_only})"
    desc = ParameterDescriptor(name=name, description=description, read_only=bool(read_only))
    if value_range is not None:
        lo, hi = value_range
        if isinstance(default, bool):
            raise TypeError(f"parameter {name}: a bool has no range")
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=int(step))]
        else:
            desc.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=float(step))
            ]
    try:
        if isinstance(default, float):
            return _declare_float(node, name, default, desc)
        return node.declare_parameter(name, default, desc).value
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        raise ValueError(f"parameter {name}: {exc}") from None


def _declare_float(node: Node, name: str, default: float, desc: ParameterDescriptor) -> float:
    """`-p gain:=1` arrives as INTEGER, which a DOUBLE parameter refuses. Declared first with
    dynamic typing (so the override is taken whatever its type), then given its real
    descriptor with the value as a float (rclpy's public set_descriptor)."""
    loose = ParameterDescriptor(name=name, description=desc.description, dynamic_typing=True)
    value = node.declare_parameter(name, default, loose).value
    if isinstance(value, bool) or not isinstance(value, int | float):
        node.undeclare_parameter(name)
        raise ValueError(f"parameter {name}: expected a number, got {value!r}")
    desc.type = ParameterType.PARAMETER_DOUBLE
    as_float = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
    return float(node.set_descriptor(name, desc, as_float).double_value)


class Heartbeater:
    """Publishes ``heartbeat`` (avalon_msgs/Heartbeat) at 2 Hz with name, sequence and pid."""

    def __init__(self, node: Node, period_s: float = HEARTBEAT_PERIOD_S) -> None:
        self._node = node
        # beat at once when a new listener (monitor, launcher test) matches: a (re)started
        # node is then seen alive as soon as discovery allows, not up to a period later
        self._pub = node.create_publisher(
            Heartbeat, "heartbeat", COMMAND, event_callbacks=PublisherEventCallbacks(matched=self._on_matched)
        )
        self._seq = 0
        self.state = Heartbeat.STATE_OK
        # Liveness is about the process, so the heartbeat runs on the steady clock even under
        # use_sim_time: at 20x sim time a 2 Hz sim-time beat would be 40 Hz of wall-clock noise.
        self._timer = node.create_timer(period_s, self.beat, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_matched(self, info) -> None:  # noqa: ANN001 - rmw_matched_status_t
        if info.current_count_change > 0:
            self.beat()

    def finish(self) -> None:
        """Say at once that this node ends on purpose (STATE_FINISHED): a health monitor
        then does not take the silence that follows for a crash and restart the node."""
        self.state = Heartbeat.STATE_FINISHED
        self.beat()

    def beat(self) -> None:
        """Publish one heartbeat now."""
        msg = Heartbeat()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.node_name = self._node.get_fully_qualified_name()
        msg.sequence = self._seq
        msg.pid = os.getpid()
        msg.state = self.state
        self._pub.publish(msg)
        self._seq += 1


class LockstepInputs:
    """The node side of :class:`avalon_common.core.lockstep.InputGate`: messages from other
    lockstep nodes reach the node's handlers only when a tick may use them.

    ``entries`` ("topic" or "topic@P", the node's ``lockstep_inputs`` parameter) name the
    gated subscriptions; empty = off, and every handler runs at once as usual. A tick at
    t_k (``run_when_ready``) uses the barrier t_{k-1} = the newest /clock before t_k; it waits
    until the gate has the producers' answers for it, feeds the released messages to their
    handlers in stamp order, then runs. After ``timeout_s`` of wall time it runs with what
    is there (counted in ``timeouts``, warned): the simulator has then timed out too.
    """

    def __init__(self, node: Node, entries: Sequence[str], timeout_s: float = 1.0) -> None:
        self._node = node
        self.gate: InputGate[Any] | None = InputGate(list(entries)) if entries else None
        self.timeout_s = timeout_s
        self.timeouts = 0
        self._handlers: dict[str, Callable[[Any], None]] = {}
        self._pending: tuple[float, Callable[[float], None], float, float] | None = None
        self._clocks: list[float] = []
        self._scheduled_t: float | None = None
        self._timer = None
        if self.gate is not None:
            node.create_subscription(ClockMsg, "/clock", self._on_clock, CLOCK)
            # polls for the timeout only while a tick waits
            self._timer = node.create_timer(0.02, self._check, clock=Clock(clock_type=ClockType.STEADY_TIME))
            self._timer.cancel()

    def apply_parameters(self, changed: dict[str, Any]) -> None:
        """Apply ``lockstep_input_timeout_s`` at run time."""
        if "lockstep_input_timeout_s" in changed:
            self.timeout_s = float(changed["lockstep_input_timeout_s"])

    @property
    def active(self) -> bool:
        """True when some input is gated."""
        return self.gate is not None

    def wrap(self, topic: str, handler: Callable[[Any], None]) -> Callable[[Any], None]:
        """The subscription callback for ``topic``: ``handler`` itself when the topic is not
        gated, else one that holds the message (stamped by its header) for a tick."""
        gate = self.gate
        if gate is None or not gate.gated(topic):
            return handler
        self._handlers[topic] = handler

        def hold(msg: Any) -> None:
            gate.offer(topic, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, msg)
            self._check()

        return hold

    def qos(self, topic: str, default: QoSProfile) -> QoSProfile:
        """The subscription QoS for ``topic``: durable (COMMAND_DURABLE, whose writers keep
        their last messages for late joiners) when gated, else ``default``."""
        return COMMAND_DURABLE if self.gate is not None and self.gate.gated(topic) else default

    def _on_clock(self, msg: ClockMsg) -> None:
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        if not self._clocks or t > self._clocks[-1]:
            self._clocks.append(t)
            del self._clocks[:-8]
        elif t < self._clocks[-1] - 1e-6:
            self._clocks = [t]  # time went back: a new run

    def _barrier(self, t: float) -> float:
        """t_{k-1} for a tick at t: the newest /clock before it (-inf before any)."""
        before = [c for c in self._clocks if c < t - 1e-6]
        return before[-1] if before else -math.inf

    def schedule_tick(
        self, tick: float, done_t: float | None, period_s: float, fn: Callable[[float], None]
    ) -> None:
        """For a node triggered by a sample (the IMU): run ``fn(tick)`` once its inputs are
        here, unless that tick already ran (``done_t``: the node's last computed tick, s)
        or was scheduled before (a sample may come twice, e.g. a re-sent period)."""
        last = max((x for x in (done_t, self._scheduled_t) if x is not None), default=None)
        if last is not None and tick <= last + 0.5 * period_s:
            return
        self._scheduled_t = tick
        self.run_when_ready(tick, fn)

    def run_when_ready(self, t: float, fn: Callable[[float], None]) -> None:
        """Run ``fn(t)`` for the tick at ``t`` s as soon as its gated inputs are here."""
        if self.gate is None:
            fn(t)
            return
        if self._pending is not None:  # a newer tick came first: the older one must not wait
            self._run(force=True)
        self._pending = (t, fn, self._barrier(t), time.monotonic())
        self._check()
        if self._pending is not None and self._timer is not None:
            self._timer.reset()

    def _check(self) -> None:
        if self._pending is not None:
            self._run(force=time.monotonic() - self._pending[3] >= self.timeout_s)

    def _run(self, force: bool) -> None:
        assert self.gate is not None and self._pending is not None
        t, fn, barrier, _since = self._pending
        missing = self.gate.missing(barrier)
        if missing and not force:
            return
        self._pending = None
        if self._timer is not None:
            self._timer.cancel()
        if missing:
            self.timeouts += 1
            self._node.get_logger().warning(
                f"lockstep inputs: tick {t:.2f} s ran without {', '.join(missing)} for "
                f"t={barrier:.2f} s (timeout #{self.timeouts})",
                throttle_duration_sec=5.0,
            )
        for topic, _stamp, msg in self.gate.release(barrier):
            self._handlers[topic](msg)
        fn(t)


def declare_string_list(
    node: Node, name: str, default: Sequence[str], description: str, read_only: str = ""
) -> list[str]:
    """Declare a string-array parameter and return its non-empty entries.

    rclpy cannot declare an empty string array with its type, and a parameter left unset
    makes every GetParameters request that names it fail (`param get`, `param dump`): an
    empty one is therefore set to an empty array of strings (rclpy's own set, before it may
    become read-only). ``read_only``: the reason it cannot change on a running node.
    """
    if read_only:
        description = f"{description}{READ_ONLY_MARK}{read_only})"
    kind = ParameterType.PARAMETER_STRING_ARRAY
    desc = ParameterDescriptor(name=name, type=kind, description=description)
    if default:
        node.declare_parameter(name, list(default), desc)
    else:
        node.declare_parameter(name, Parameter.Type.STRING_ARRAY, desc)
    try:
        entries = list(node.get_parameter(name).value or [])
    except ParameterUninitializedException:
        Node.set_parameters(node, [Parameter(name, Parameter.Type.STRING_ARRAY, [])])
        entries = []
    if read_only:
        node.set_descriptor(
            name, ParameterDescriptor(name=name, type=kind, description=description, read_only=True)
        )
    return [e for e in entries if e.strip()]


LOCKSTEP_INPUTS_FIXED = "the gated subscriptions are made at start-up"


def declare_lockstep_inputs(node: Node) -> LockstepInputs:
    """Declare ``lockstep_inputs`` (string array, unset = none gated; read-only) and
    ``lockstep_input_timeout_s`` (applied at run time on an :class:`AvalonNode`) on ``node``
    and return its :class:`LockstepInputs`.

    ValueError (one line) for a bad entry.
    """
    entries = declare_string_list(
        node,
        "lockstep_inputs",
        [],
        "inputs from other lockstep nodes a tick at t_k takes only up to t_k-1, "
        "waiting for them ('topic' = every period, 'topic@P' = a node ticking "
        "every P s); unset = none (not in a lockstep simulation)",
        read_only=LOCKSTEP_INPUTS_FIXED,
    )
    timeout = declare(
        node,
        "lockstep_input_timeout_s",
        1.0,
        "wall seconds a tick waits for its lockstep inputs before it runs anyway",
        (0.01, 10.0),
    )
    try:
        inputs = LockstepInputs(node, entries, timeout)
    except ValueError as exc:
        raise ValueError(f"parameter lockstep_inputs: {exc}") from None
    if isinstance(node, AvalonNode):
        node.on_parameters(inputs.apply_parameters, ["lockstep_input_timeout_s"])
    return inputs


class PeriodicTick:
    """Calls ``callback(t)`` (t in s) ``rate_hz`` times per second of the node's clock.

    On wall time it is a timer. Under ``use_sim_time`` it ticks from the /clock messages
    themselves, on the grid k / rate_hz: rclpy's sim-time timers (in the events executor)
    were seen to skip a tick now and then at 10x, and a lockstep simulator that waits for
    the node's output would then stall. /clock comes after the sensor samples of its period,
    so a tick sees all data up to t.
    """

    def __init__(
        self,
        node: Node,
        rate_hz: float,
        callback: Callable[[float], None],
        inputs: LockstepInputs | None = None,
    ) -> None:
        self._node = node
        self._callback = callback
        self._inputs = inputs
        self._timer = None
        self._sub = None
        self._grid: GridTicker | None = None
        self.set_rate(rate_hz)

    def set_rate(self, rate_hz: float) -> None:
        """Change the rate (Hz) at once."""
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
            self._timer = None
        if self._node.get_parameter("use_sim_time").value:
            self._grid = GridTicker(rate_hz)
            if self._sub is None:
                self._sub = self._node.create_subscription(ClockMsg, "/clock", self._on_clock, CLOCK)
        else:
            if self._sub is not None:
                self._node.destroy_subscription(self._sub)
                self._sub = None
            self._timer = self._node.create_timer(
                1.0 / rate_hz, lambda: self._callback(self._node.get_clock().now().nanoseconds * 1e-9)
            )

    @property
    def on_sim_clock(self) -> bool:
        """True when ticking from /clock (use_sim_time)."""
        return self._sub is not None

    def _on_clock(self, msg: ClockMsg) -> None:
        tick = self._grid.due(msg.clock.sec + msg.clock.nanosec * 1e-9) if self._grid else None
        if tick is not None:
            if self._inputs is not None:
                self._inputs.run_when_ready(tick, self._callback)
            else:
                self._callback(tick)


_ARRAY_TYPES = frozenset(
    {
        Parameter.Type.BYTE_ARRAY,
        Parameter.Type.BOOL_ARRAY,
        Parameter.Type.INTEGER_ARRAY,
        Parameter.Type.DOUBLE_ARRAY,
        Parameter.Type.STRING_ARRAY,
    }
)


class AvalonNode(Node):
    """A Node with a heartbeat, diagnostics (``/diagnostics`` at 1 Hz: the ``inputs`` task and
    whatever the node adds to ``self.diagnostics``) and declared parameters that mean what
    they say.

    Every parameter is either applied at run time by a listener that names it
    (:meth:`on_parameters`), which checks the new values (through the node's core) and
    raises ValueError with the reason to refuse them, or declared read-only with the reason
    (:func:`declare`), which a set is refused with. A set of a parameter no listener names
    is refused too (no silent success). An INTEGER value for a DOUBLE parameter is taken as
    the float (``param set /sailor kp 3``), an empty array as an empty array of the
    parameter's type.
    """

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.heartbeat = Heartbeater(self)
        self.diagnostics = DiagnosticUpdater(self)
        self._param_listeners: list[tuple[frozenset[str], Callable[[dict[str, Any]], None]]] = []
        self.add_pre_set_parameters_callback(self._coerce)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def declare(
        self,
        name: str,
        default: Any,
        description: str,
        value_range: tuple[float, float] | None = None,
        step: float = 0.0,
        read_only: bool | str = False,
    ) -> Any:
        """See :func:`declare`."""
        return declare(self, name, default, description, value_range, step, read_only)

    def on_parameters(self, listener: Callable[[dict[str, Any]], None], names: Iterable[str]) -> None:
        """Call ``listener({name: value})`` before parameters among ``names`` change at run time
        (all changed values of one set, so it can check them together); a ValueError or
        TypeError it raises refuses the whole set with its message."""
        self._param_listeners.append((frozenset(names), listener))

    def live_parameters(self) -> frozenset[str]:
        """Names some listener applies at run time."""
        return frozenset().union(*(names for names, _ in self._param_listeners))

    def unhandled_parameters(self) -> list[str]:
        """Declared parameters that are neither read-only nor applied by a listener (should be none)."""
        live = self.live_parameters()
        return sorted(
            n
            for n in self.list_parameters([], 0).names
            if n not in live and n not in RCLPY_PARAMETERS and not self.describe_parameter(n).read_only
        )

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        """rclpy's, after refusing read-only (with the reason), rclpy's own and unhandled parameters."""
        reason = self._refusal(parameter_list)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
        return super().set_parameters_atomically(parameter_list)

    def set_parameters(self, parameter_list: list[Parameter]) -> list[SetParametersResult]:
        """One :meth:`set_parameters_atomically` per parameter, as rclpy does."""
        return [self.set_parameters_atomically([p]) for p in parameter_list]

    def _refusal(self, params: list[Parameter]) -> str:
        live = self.live_parameters()
        for p in params:
            if not self.has_parameter(p.name):
                continue  # rclpy raises ParameterNotDeclaredException
            if p.name == "use_sim_time":
                return f"parameter use_sim_time is read-only: {USE_SIM_TIME_FIXED}"
            desc = self.describe_parameter(p.name)
            if desc.read_only:
                why = read_only_reason(desc.description) or desc.description or "fixed at start-up"
                return f"parameter {p.name} is read-only: {why}"
            if p.name not in live and p.name not in RCLPY_PARAMETERS:
                return f"parameter {p.name} has no run-time handler in {self.get_name()}"
        return ""

    def _coerce(self, params: list[Parameter]) -> list[Parameter]:
        """Values a user types that rclpy would refuse for their type: an integer for a
        double (``kp 3``), integers for a double array, and an empty array (which carries
        no element type: ``critical_nodes []``) for any array parameter."""
        out = []
        for p in params:
            declared = (
                Parameter.Type(self.describe_parameter(p.name).type) if self.has_parameter(p.name) else None
            )
            if declared is Parameter.Type.DOUBLE and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            elif declared is Parameter.Type.DOUBLE_ARRAY and p.type_ == Parameter.Type.INTEGER_ARRAY:
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in p.value])
            elif declared in _ARRAY_TYPES and p.type_ in _ARRAY_TYPES and len(p.value) == 0:
                p = Parameter(p.name, declared, [])
            out.append(p)
        return out

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        # Ranges and types are enforced by rclpy from the descriptors; the listeners check
        # the values against each other (the core) and apply them.
        changed = {p.name: p.value for p in params}
        for names, listener in self._param_listeners:
            if names.isdisjoint(changed):
                continue
            try:
                listener(changed)
            except (ValueError, TypeError) as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            except Exception as exc:  # noqa: BLE001 - a failed apply must not end the node
                self.get_logger().error(f"applying {', '.join(sorted(changed))} failed: {exc!r}")
                return SetParametersResult(successful=False, reason=f"{type(exc).__name__}: {exc}")
        return SetParametersResult(successful=True)


NodeT = TypeVar("NodeT", bound=Node)


EXECUTOR_ENV = "AVALON_EXECUTOR"  # events (default) | single | multi


def make_executor(multithreaded: bool = False, context: rclpy.Context | None = None):
    """The executor our nodes spin in.

    rclpy's EventsExecutor (C++, rclpy.experimental) by default: the Python executors rebuild
    a wait set per callback, which costs more CPU per message than our callbacks do and made
    the accelerated simulation CPU-bound. ``AVALON_EXECUTOR=single|multi`` picks rclpy's
    SingleThreaded/MultiThreadedExecutor instead (e.g. to compare or to debug).
    """
    choice = os.environ.get(EXECUTOR_ENV, "multi" if multithreaded else "events")
    if choice == "multi":
        return MultiThreadedExecutor(context=context)
    if choice == "single":
        return SingleThreadedExecutor(context=context)
    if choice != "events":
        raise ValueError(f"{EXECUTOR_ENV}={choice!r}: expected events, single or multi")
    from rclpy.experimental import EventsExecutor

    return EventsExecutor(context=context)


def spin_node(
    factory: Callable[[], NodeT], args: Sequence[str] | None = None, multithreaded: bool = False
) -> int:
    """Jazzy-safe main(): init, build the node, spin until Ctrl-C/SIGTERM/shutdown, clean up.

    SIGINT/SIGTERM only set a flag that the spin loop checks every 0.1 s: an exception raised
    inside a callback of the events executor (as rclpy's own handler would raise) is fatal
    there instead of ending the spin. A user mistake raised as ValueError during
    construction prints one line, no traceback.
    """
    rclpy.init(
        args=list(args) if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO
    )
    stop: list[int] = []
    old = {
        sig: signal.signal(sig, lambda signum, _frame: stop.append(signum))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    node: Node | None = None
    executor = None
    code = 0
    try:
        node = factory()
        executor = make_executor(multithreaded)
        executor.add_node(node)
        # spin_once in a loop: EventsExecutor.spin() (rclpy 7.1) ran no callbacks here
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # bad parameter/config given by the user
        print(f"error: {exc}", file=sys.stderr)
        code = 2
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        code = code or int(getattr(node, "exit_code", 0) or 0)  # a node that stopped itself on purpose
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
