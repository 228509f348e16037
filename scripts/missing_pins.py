"""Print the pins of a requirements file whose distribution this interpreter does not have.

`scripts/setup` runs it with a sourced ROS install's python3, so that Avalon's venv (which sees
the system's site packages) adds only what the system lacks and never shadows what ROS was built
against (its numpy, its PyYAML). Usage: python3 scripts/missing_pins.py requirements.txt
"""

from __future__ import annotations

import importlib.metadata as md
import re
import sys
from pathlib import Path


def missing(lines: list[str]) -> list[str]:
    """The ``name==version`` lines whose distribution is not installed (any version)."""
    out = []
    for line in lines:
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name = re.split(r"[=<>!~\[ ;]", line, maxsplit=1)[0]
        try:
            md.distribution(name)
        except md.PackageNotFoundError:
            out.append(line)
    return out


if __name__ == "__main__":
    print("\n".join(missing(Path(sys.argv[1]).read_text().splitlines())))
