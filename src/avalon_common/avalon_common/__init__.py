"""Shared pure helpers: angles, geodesy, the boat model, polar, QoS, heartbeat, message conversions."""
