"""Where the real captures the tests read live: ``tests/data`` (provenance in its README)."""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"
