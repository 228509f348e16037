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
# sessions (or a developer's running stack) never see each other's traffic. The ids are 10-119:
# below the range `avalon sim` probes for a free domain (120-232), so a run a test starts without
# ROS_DOMAIN_ID never lands in a test session's domain. Under pytest-xdist (scripts/test runs two
# workers) the controller picks the session's domain and worker gwK takes the K-th one after it.
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
if _WORKER.startswith("gw"):
    _base = int(os.environ.setdefault("AVALON_TEST_DOMAIN_BASE", os.environ["ROS_DOMAIN_ID"]))
    os.environ["ROS_DOMAIN_ID"] = str(10 + (_base - 10 + int(_WORKER[2:])) % 110)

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


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "heavy: a module that runs for minutes; scheduled first so a parallel run does not end on it",
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Heavy modules first (a stable sort, the same in every xdist worker): with tests spread over
    workers by file, the run's length is then the longest worker's, not one heavy file's tail."""
    items.sort(key=lambda item: item.get_closest_marker("heavy") is None)
