"""Benchmark registry: every `bench/*_bench.py` registers functions with `@benchmark`.

`scripts/avalon bench` imports all bench modules, runs each registered function and prints
(or writes as JSON) `{"name", "value", "unit", "goal"}`. A benchmark returns one number,
usually a median over repeats; names are fixed so results compare across sessions.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

BenchFn = Callable[[], float]


@dataclass(frozen=True)
class Benchmark:
    """One registered benchmark: a name like ``sim.core_step_us``, its unit and goal text."""

    name: str
    unit: str
    goal: str
    fn: BenchFn
    module: str


REGISTRY: dict[str, Benchmark] = {}


def benchmark(name: str, unit: str, goal: str = "") -> Callable[[BenchFn], BenchFn]:
    """Register ``fn`` under ``name``; ``goal`` is human-readable, e.g. ``"<= 20"``."""

    def register(fn: BenchFn) -> BenchFn:
        if name in REGISTRY and REGISTRY[name].fn is not fn:
            raise ValueError(f"benchmark {name!r} registered twice")
        REGISTRY[name] = Benchmark(name, unit, goal, fn, fn.__module__)
        return fn

    return register


def discover() -> dict[str, Benchmark]:
    """Import every ``bench/*_bench.py`` module so its benchmarks register."""
    here = Path(__file__).resolve().parent
    for info in pkgutil.iter_modules([str(here)]):
        if info.name.endswith("_bench"):
            importlib.import_module(f"bench.{info.name}")
    return dict(sorted(REGISTRY.items()))
