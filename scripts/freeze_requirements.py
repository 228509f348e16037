"""Write the pins from the working .venv: every wheel-installed distribution, in two files.

- ``requirements-ros.txt``: the ROS 2 Jazzy wheels and the build tools that come with a ROS
  install (colcon, catkin_pkg, empy, lark): installed only when no ROS install is sourced.
- ``requirements.txt``: everything else Avalon needs, installed in both modes.

Run as `.venv/bin/python scripts/freeze_requirements.py` after adding a dependency (in a
workspace bootstrapped from the wheels, so that both lists are complete).
The ROS wheels also drop `*.egg-info` folders of their Python packages into site-packages
(rclpy, std_msgs, ...); those are not installable distributions and are left out.
"""

from __future__ import annotations

import importlib.metadata as md
from pathlib import Path

HEADER = """# Every Python dependency of Avalon that a ROS install does not bring, pinned: scripts/setup
# installs exactly this file (and requirements-ros.txt when no ROS 2 Jazzy install is sourced).
# Top level: numpy, scipy, rosbags, pyserial, pyais, pynmeagps, matplotlib, pytest; ruff and mypy
# (the hygiene gate); eccodes, cfgrib, xarray, global-land-mask and weatherrouting (GRIB weather
# and routing); dask and distributed, pyarrow (campaigns); foxglove-sdk and websockets (Foxglove).
# Regenerate with: .venv/bin/python scripts/freeze_requirements.py
"""
ROS_HEADER = """# The ROS 2 Jazzy wheels from PyPI and the build tools a ROS install has (colcon, catkin_pkg,
# empy, lark), pinned: scripts/setup installs them into .venv only when no ROS install is sourced.
# Top level: ros-jazzy-rclpy[fastrtps], ros-jazzy-common-interfaces, the ament/rosidl wheels that
# building avalon_msgs needs, colcon. Regenerate with: .venv/bin/python scripts/freeze_requirements.py
"""
ROS_TOOLS = {"catkin-pkg", "empy", "lark-parser"}


def is_ros(name: str) -> bool:
    """Whether a distribution comes with a ROS install rather than from Avalon's own list."""
    return name.startswith(("ros-", "colcon-")) or name in ROS_TOOLS


def main() -> None:
    pins = {}
    for dist in md.distributions():
        path = getattr(dist, "_path", None)
        name = dist.metadata["Name"]
        if path is None or not str(path).endswith(".dist-info") or name.lower() == "pip":
            continue
        pins[name.lower()] = f"{name}=={dist.version}"
    root = Path(__file__).resolve().parents[1]
    ros = sorted(k for k in pins if is_ros(k))
    rest = sorted(k for k in pins if not is_ros(k))
    (root / "requirements.txt").write_text(HEADER + "\n".join(pins[k] for k in rest) + "\n")
    (root / "requirements-ros.txt").write_text(ROS_HEADER + "\n".join(pins[k] for k in ros) + "\n")
    print(f"wrote {len(rest)} pins to requirements.txt and {len(ros)} to requirements-ros.txt")


if __name__ == "__main__":
    main()
