"""Health monitor: sensor faults, dead nodes, yaw-rate residual, blocked rudder, diagnostics."""
