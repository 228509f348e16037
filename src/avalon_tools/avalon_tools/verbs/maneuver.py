"""`avalon maneuver spiral|zigzag`: thesis 4.2-4.3 maneuver tests (implemented in avalon_control)."""

from avalon_control.core.maneuver_cli import add_arguments, main  # noqa: F401
