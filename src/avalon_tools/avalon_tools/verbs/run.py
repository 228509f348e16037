"""`avalon run PKG EXE [args...]`: exec an installed node exactly like `ros2 run`."""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence

from ..core.errors import CliError
from ..core.resolve import ResolveError, executables, resolve_executable


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("package", help="package name, e.g. avalon_sim")
    parser.add_argument("executable", help="executable name, e.g. simulator")
    parser.add_argument(
        "args", nargs=argparse.REMAINDER, help="passed through, e.g. --ros-args -p x:=1 --params-file f.yaml"
    )


def run_passthrough(argv: Sequence[str]) -> int:
    """Parse only PKG EXE; everything after them goes to the executable untouched."""
    if not argv or argv[0] in ("-h", "--help"):
        p = argparse.ArgumentParser(prog="avalon run", description="run one node executable, like `ros2 run`")
        add_arguments(p)
        p.print_help()
        return 0
    if len(argv) < 2:
        try:
            names = ", ".join(executables(argv[0])) or "none"
        except ResolveError as exc:
            raise CliError(str(exc)) from None
        raise CliError(f"missing executable name (package '{argv[0]}' has: {names})")
    try:
        path = resolve_executable(argv[0], argv[1])
    except ResolveError as exc:
        raise CliError(str(exc)) from None
    os.execv(str(path), [str(path), *argv[2:]])
    return 0  # not reached


def main(args: argparse.Namespace) -> int:
    return run_passthrough([args.package, args.executable, *args.args])
