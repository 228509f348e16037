"""Simulator: thesis 3-DOF sailboat model integration, environment, sensors, AIS traffic, faults,
/clock, lockstep, HIL ptys."""
