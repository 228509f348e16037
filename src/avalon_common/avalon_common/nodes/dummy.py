"""A minimal node for tests and profiles: heartbeats, declares `x`, optional `label`.

`ros2 run avalon_common dummy_node --ros-args -p x:=1` prints its parameters once at start
(so a test can compare it with running the installed script directly) and then heartbeats.
"""

from __future__ import annotations

from avalon_common.ros.node import AvalonNode, spin_node


class DummyNode(AvalonNode):
    """Heartbeats at 2 Hz; parameter ``x`` (float) and ``label`` (string)."""

    def __init__(self) -> None:
        super().__init__("dummy")
        x = self.declare("x", 0.0, "an example number, printed at start", (-1e9, 1e9))
        label = self.declare("label", "", "an example string, printed at start")
        self.get_logger().info(f"dummy started: name={self.get_fully_qualified_name()} x={x} label={label!r}")
        print(f"params: x={x} label={label}", flush=True)
        exit_after_s = self.declare(
            "exit_after_s",
            0.0,
            "exit with code 3 after this many seconds (0 = never); "
            "lets tests exercise the launcher's restart limit",
            (0.0, 1e6),
        )
        if exit_after_s > 0.0:
            self.create_timer(exit_after_s, self._exit)

    def _exit(self) -> None:
        self.get_logger().error("exit_after_s reached, exiting with code 3")
        raise SystemExit(3)


def main(args: list[str] | None = None) -> None:
    raise SystemExit(spin_node(DummyNode, args))


if __name__ == "__main__":
    main()
