"""`avalon foxglove [--host 127.0.0.1] [--port 8765]`: serve the live graph to Foxglove."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..nodes.foxglove_bridge import add_foxglove_arguments

    add_foxglove_arguments(parser)


def main(args: argparse.Namespace) -> int:
    from ..nodes.foxglove_bridge import run_bridge

    return run_bridge(args)
