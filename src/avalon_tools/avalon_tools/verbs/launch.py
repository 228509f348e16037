"""`avalon launch PROFILE [--duration S] [--run-dir DIR] [--record DIR]`: start a profile.

One process per node; the same as the ``launcher`` console script (:mod:`avalon_tools.nodes.launcher`).
"""

from __future__ import annotations

import argparse

from ..core.errors import CliError
from ..core.profile import ProfileError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..nodes.launcher import add_launch_arguments

    add_launch_arguments(parser)


def main(args: argparse.Namespace) -> int:
    from ..nodes.launcher import launch

    try:
        return launch(args)
    except ProfileError as exc:
        raise CliError(str(exc)) from None
