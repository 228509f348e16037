"""Write requirements.txt from the working .venv: every wheel-installed distribution, pinned.

Run as `.venv/bin/python scripts/freeze_requirements.py` after adding a dependency.
The ROS wheels also drop `*.egg-info` folders of their Python packages into site-packages
(rclpy, std_msgs, ...); those are not installable distributions and are left out.
"""

from __future__ import annotations

import importlib.metadata as md
from pathlib import Path

HEADER = """# Every Python dependency of Avalon, pinned: scripts/setup installs exactly this file.
# Top level: ros-jazzy-rclpy[fastrtps], ros-jazzy-common-interfaces, the ament/rosidl wheels that
# building avalon_msgs needs, colcon, numpy, scipy, rosbags, pyserial, pyais, pynmeagps,
# matplotlib, pytest; ruff and mypy (the hygiene gate); eccodes, cfgrib, xarray, global-land-mask and
# weatherrouting (GRIB weather and routing); dask and distributed, pyarrow (campaigns); foxglove-sdk and
# websockets (Foxglove). Regenerate with: .venv/bin/python scripts/freeze_requirements.py
"""


def main() -> None:
    pins = {}
    for dist in md.distributions():
        path = getattr(dist, "_path", None)
        name = dist.metadata["Name"]
        if path is None or not str(path).endswith(".dist-info") or name.lower() == "pip":
            continue
        pins[name.lower()] = f"{name}=={dist.version}"
    out = Path(__file__).resolve().parents[1] / "requirements.txt"
    out.write_text(HEADER + "\n".join(pins[k] for k in sorted(pins)) + "\n")
    print(f"wrote {len(pins)} pins to {out}")


if __name__ == "__main__":
    main()
