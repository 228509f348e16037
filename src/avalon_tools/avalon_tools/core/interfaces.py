"""Installed interface definitions (.msg/.srv/.action under each package's share folder).

`avalon interface list|show` reads them as `ros2 interface` does: `show` prints a type's
definition with every nested type expanded below its field, one tab deeper per level.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

from .errors import CliError

KINDS = ("msg", "srv", "action")
PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
_ARRAY_SUFFIX = re.compile(r"\[[^\]]*\]$")
_BOUNDED_STRING = re.compile(r"^w?string<=\d+$")


def split_type(type_name: str) -> tuple[str, str, str]:
    """'pkg/msg/Name' (or 'pkg/Name', a message) -> (pkg, kind, Name); CliError when malformed."""
    parts = type_name.strip().split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] not in KINDS or not all(parts):
        raise CliError(f"'{type_name}' is not an interface type (expected pkg/msg|srv|action/Name)")
    return parts[0], parts[1], parts[2]


def installed_interfaces(shares: Mapping[str, str | Path]) -> dict[str, list[str]]:
    """kind -> sorted 'pkg/kind/Name' of every definition file found under the share folders."""
    found: dict[str, list[str]] = {k: [] for k in KINDS}
    for pkg, share in shares.items():
        for kind in KINDS:
            folder = Path(share) / kind
            if folder.is_dir():
                found[kind] += [f"{pkg}/{kind}/{p.stem}" for p in folder.glob(f"*.{kind}")]
    return {k: sorted(v) for k, v in found.items()}


def definition_text(type_name: str, shares: Mapping[str, str | Path]) -> str:
    """The raw text of a definition file; CliError naming the type when it is not installed."""
    pkg, kind, name = split_type(type_name)
    if pkg not in shares:
        raise CliError(f"unknown package '{pkg}' (is it built and sourced?)")
    path = Path(shares[pkg]) / kind / f"{name}.{kind}"
    if not path.is_file():
        raise CliError(f"package '{pkg}' has no {kind} type '{name}'")
    return path.read_text()


def expand_definition(type_name: str, shares: Mapping[str, str | Path], comments: bool = True) -> str:
    """``ros2 interface show``: the definition, each nested message expanded one tab deeper."""
    pkg, _, _ = split_type(type_name)
    lines = _expand(definition_text(type_name, shares), pkg, shares, comments, depth=0, seen=())
    return "".join(line + "\n" for line in lines)


def _expand(
    text: str,
    pkg: str,
    shares: Mapping[str, str | Path],
    comments: bool,
    depth: int,
    seen: tuple[str, ...],
) -> list[str]:
    out: list[str] = []
    indent = "\t" * depth
    for raw in text.splitlines():
        line = raw.rstrip()
        code = line.split("#", 1)[0].strip()
        if not comments:
            if not code:
                continue
            line = code
        out.append(indent + line if line else "")
        nested = _nested_type(code, pkg)
        if nested and nested not in seen:
            nested_pkg = nested.split("/")[0]
            sub = definition_text(nested, shares)
            out += _expand(sub, nested_pkg, shares, comments, depth + 1, (*seen, nested))
    return out


def _nested_type(code: str, pkg: str) -> str | None:
    """'pkg/msg/Name' of a field line's type when it is a message, else None (constants too)."""
    if not code or code == "---":
        return None
    tokens = code.split()
    if len(tokens) < 2 or "=" in tokens[1] or (len(tokens) > 2 and tokens[2].startswith("=")):
        return None  # a constant (TYPE NAME=VALUE)
    base = _ARRAY_SUFFIX.sub("", tokens[0])
    if base in PRIMITIVES or _BOUNDED_STRING.match(base):
        return None
    if base == "Header":
        return "std_msgs/msg/Header"
    if "/" in base:
        p, name = base.split("/")[0], base.split("/")[-1]
        return f"{p}/msg/{name}"
    return f"{pkg}/msg/{base}"
