"""Avalon's benchmarks: ``python -m bench [NAME...]`` from the workspace (``scripts/avalon bench`` runs it).

Importing the package puts every source package (``src/<pkg>``) and the test utilities
(``tests/``: rosutil, datafiles) on ``sys.path`` once for every bench module, so a module
also runs on its own (``python -m bench.nav_bench``) from a checkout.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _path in [*sorted(p for p in (ROOT / "src").iterdir() if (p / "setup.py").exists()), ROOT / "tests"]:
    if str(_path) not in sys.path:
        sys.path.insert(0, str(_path))
