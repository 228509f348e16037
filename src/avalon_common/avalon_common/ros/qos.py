"""The six QoS profiles of the graph (sensor, command, command_durable, events, latched, clock),
so publishers and subscribers always match.

The rule: a high-rate sample stream is SENSOR (best effort: a late sample is worth less than the
next one); a command, status or event is reliable (COMMAND, EVENTS)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Sensor streams: best effort, keep last 5 (a late sample is worth less than a new one).
SENSOR = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=5,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
#: Commands and status: reliable, keep last 10.
COMMAND = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: What lockstep nodes answer with (heading command, health status, avoidance status,
#: actuator command): COMMAND, but the writer keeps its last 10 for late joiners. A node
#: that takes it through ``lockstep_inputs`` subscribes durable too, so a message sent before
#: its subscription had matched still reaches it (the simulator may already have moved on
#: because of it). Readers asking for VOLATILE (COMMAND) match it as usual.
COMMAND_DURABLE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: Event streams (AIS reports): each message is one ship's update and a lost one is a ship the
#: tracker does not see, so reliable, with a history deep enough for a burst (a VHF channel
#: carries at most ~75 reports/s; 1000 is over 10 s of them).
EVENTS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: Routes and mission status: reliable, transient local, depth 1 (late joiners get the last one).
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: /clock: reliable so a lockstep run never loses a tick.
CLOCK = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

PROFILES = {
    "sensor": SENSOR,
    "command": COMMAND,
    "command_durable": COMMAND_DURABLE,
    "events": EVENTS,
    "latched": LATCHED,
    "clock": CLOCK,
}
