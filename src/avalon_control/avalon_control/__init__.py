"""Sailor: sail trim and cascaded yaw-rate rudder controller with model inversion."""
