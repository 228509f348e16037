"""`avalon launch PROFILE [--duration S] [--run-dir DIR]`: start a profile, one process per node."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from ..core.errors import CliError
from ..core.profile import ProfileError, load_profile


def profile_path(name_or_path: str) -> Path:
    """A path, or the name of a bundled profile (sim, hil, boat, replay)."""
    p = Path(name_or_path)
    if p.exists() or p.suffix in (".yaml", ".yml"):
        return p
    from ..core.resolve import ResolveError, package_prefix

    try:
        bundled = (
            package_prefix("avalon_tools") / "share" / "avalon_tools" / "profiles" / f"{name_or_path}.yaml"
        )
    except ResolveError:
        return p
    return bundled


def default_run_dir(profile: Path) -> Path:
    root = Path(os.environ.get("AVALON_ROOT", "."))
    return root / "runs" / f"{time.strftime('%Y%m%d-%H%M%S')}-{profile.stem}"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("profile", help="profile YAML, or a bundled profile name: sim, hil, boat, replay")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="stop after S wall seconds (default: until Ctrl-C)",
    )
    parser.add_argument(
        "--run-dir", type=Path, default=None, help="where logs go (default runs/<time>-<profile>)"
    )
    parser.add_argument(
        "--record",
        type=Path,
        default=None,
        metavar="DIR",
        help="record every topic of the run into a bag at DIR",
    )


def main(args: argparse.Namespace) -> int:
    path = profile_path(args.profile)
    try:
        profile = load_profile(path)
    except ProfileError as exc:
        raise CliError(str(exc)) from None
    run_dir = args.run_dir or default_run_dir(path)
    if args.record is not None:
        from . import bag

        profile = bag.with_recorder(profile, args.record)
    from ..nodes.launcher import run_launcher

    return run_launcher(profile, run_dir, duration_s=args.duration)


def main_argv(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="launcher")
    add_arguments(parser)
    try:
        return main(parser.parse_args(argv))
    except CliError as exc:
        import sys

        print(f"launcher: error: {exc}", file=sys.stderr)
        return 2
