"""Session-wide test setup: sources on sys.path, a private ROS domain per session, the `procs` fixture."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from rosutil import Processes

ROOT = Path(__file__).resolve().parents[1]
for pkg in sorted((ROOT / "src").iterdir()):
    if (pkg / "setup.py").exists() and str(pkg) not in sys.path:
        sys.path.insert(0, str(pkg))

# Each test session gets its own DDS domain and stays on this host, so parallel
# sessions (or a developer's running stack) never see each other's traffic.
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

if str(ROOT / "tests") not in sys.path:
    sys.path.insert(0, str(ROOT / "tests"))  # shared test modules: rosutil, datafiles


@pytest.fixture
def procs_close_timeout_s() -> float:
    """Seconds the ``procs`` fixture gives its processes to stop on SIGINT; a module may override it."""
    return 5.0


@pytest.fixture
def procs(procs_close_timeout_s: float) -> Iterator[Processes]:
    """Processes started by a test (:class:`rosutil.Processes`), all stopped at teardown."""
    from rosutil import Processes

    p = Processes()
    try:
        yield p
    finally:
        p.close(timeout_s=procs_close_timeout_s)
