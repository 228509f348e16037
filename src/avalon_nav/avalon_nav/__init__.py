"""Navigation: skipper, polar-optimal navigator, velocity-obstacle avoidance."""
