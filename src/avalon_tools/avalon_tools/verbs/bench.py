"""`avalon bench [NAME...] [--json FILE] [--list]`: the workspace's benchmarks (``python -m bench``).

The benchmarks and their runner are the workspace's ``bench/`` package, not part of an
installed package: this verb finds the workspace (``AVALON_ROOT``, set by
``scripts/env.sh``) and runs ``python -m bench`` there with the arguments untouched.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from ..core.errors import CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("args", nargs=argparse.REMAINDER, help="passed to `python -m bench` (see --help)")


def workspace() -> Path:
    """The workspace root holding ``bench/``; CliError when it cannot be found."""
    root = os.environ.get("AVALON_ROOT")
    if not root:
        raise CliError("AVALON_ROOT is not set; run `scripts/avalon bench` or source scripts/env.sh")
    if not (Path(root) / "bench" / "__main__.py").is_file():
        raise CliError(f"no benchmarks in '{root}' (bench/__main__.py is missing)")
    return Path(root)


def run_passthrough(argv: Sequence[str]) -> int:
    """Replace this process by ``python -m bench ARGV`` with the workspace on PYTHONPATH.

    PYTHONPATH rather than a change of directory, so a relative ``--json FILE`` still
    names a file in the caller's directory."""
    root = workspace()
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env.get("PYTHONPATH", "")) if p)
    os.execve(sys.executable, [sys.executable, "-m", "bench", *argv], env)
    return 0  # not reached


def main(args: argparse.Namespace) -> int:
    return run_passthrough(args.args)
