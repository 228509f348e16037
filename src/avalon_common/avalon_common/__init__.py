"""Shared pure code: angles, geodesy, the boat model, polar, QoS, heartbeat, message conversions."""
