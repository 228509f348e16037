"""`avalon dashboard [--host 127.0.0.1] [--port 8080]`: serve the live web dashboard."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..nodes.dashboard import add_dashboard_arguments

    add_dashboard_arguments(parser)


def main(args: argparse.Namespace) -> int:
    from ..nodes.dashboard import run_dashboard

    return run_dashboard(args)
