"""Point the ROS wheels' exported CMake files at this interpreter.

The ros-jazzy-* wheels were built in a manylinux container, and their exported CMake
targets (e.g. std_msgs::std_msgs__rosidl_generator_py) name that builder's Python include
dir `/opt/python/cpXY-cpXY/include/pythonX.Y` and its numpy include dir. CMake refuses
imported targets with non-existent include paths, so building avalon_msgs fails until they
are rewritten to the paths of the prefix the wheels were installed into (a venv, or a
`pip install --prefix` folder) and of this interpreter. Idempotent: a second run finds nothing
to change.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

BUILDER = re.compile(r"/opt/python/cp\d+-cp\d+[a-z]*(/[^;\"\s)]*)?")


def replacement(match: re.Match[str], prefix: str) -> str:
    """Map one builder path to the matching path under ``prefix`` with this interpreter."""
    rest = match.group(1) or ""
    if "numpy" in rest:
        return numpy.get_include()
    if rest.startswith("/include/python"):
        return sysconfig.get_paths()["include"]
    if rest.startswith("/lib/python") and "site-packages" in rest:
        tail = rest.split("site-packages", 1)[1]
        return sysconfig.get_paths(vars={"base": prefix, "platbase": prefix})["purelib"] + tail
    if rest.startswith("/bin/python"):
        return sys.executable
    return prefix + rest


def main(prefix: str) -> int:
    changed = 0
    for path in Path(prefix, "share").rglob("*.cmake"):
        text = path.read_text(errors="surrogateescape")
        if "/opt/python/" not in text:
            continue
        new = BUILDER.sub(lambda m: replacement(m, prefix), text)
        if new != text:
            path.write_text(new, errors="surrogateescape")
            changed += 1
    print(f"fix_wheel_cmake: rewrote {changed} exported CMake file(s) under {prefix}/share")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix))
