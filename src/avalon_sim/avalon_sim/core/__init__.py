"""Pure simulator core (no rclpy): environment, sensors, servos, AIS traffic, faults,
scenarios and the :class:`Simulation` that integrates the shared boat model.

Main entry points: :func:`load_scenario`, :class:`Simulation`, :func:`run_closed_loop`.
"""

from .errors import FaultError, ScenarioError, SimError
from .samples import (
    ActuatorCommand,
    ActuatorStateSample,
    AisReport,
    FaultEvent,
    GpsFix,
    GpsVel,
    ImuSample,
    SensorEvent,
    WindSample,
)
from .scenario import Scenario, config_path, load_scenario
from .simulation import Simulation, Trajectory, Truth, run_closed_loop

__all__ = [
    "ActuatorCommand",
    "ActuatorStateSample",
    "AisReport",
    "FaultError",
    "FaultEvent",
    "GpsFix",
    "GpsVel",
    "ImuSample",
    "Scenario",
    "ScenarioError",
    "SensorEvent",
    "SimError",
    "Simulation",
    "Trajectory",
    "Truth",
    "WindSample",
    "config_path",
    "load_scenario",
    "run_closed_loop",
]
