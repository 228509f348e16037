"""DeferredGc: automatic collection off, cycles freed exactly when collect() is called."""

from __future__ import annotations

import gc
import weakref

import pytest

from avalon_common.core.gc_control import DeferredGc


class _Node:
    def __init__(self) -> None:
        self.other: _Node | None = None


def _cycle() -> weakref.ref:
    a, b = _Node(), _Node()
    a.other, b.other = b, a
    return weakref.ref(a)


@pytest.fixture
def deferred():
    d = DeferredGc(young_every=2, full_every=4)
    yield d
    d.stop()
    assert gc.isenabled()


def test_collection_happens_only_when_asked(deferred) -> None:
    deferred.start()
    assert not gc.isenabled() and deferred.active
    assert gc.get_freeze_count() > 0  # what existed at start is frozen
    refs = [_cycle() for _ in range(2000)]  # far past the automatic threshold (700)
    assert all(r() is not None for r in refs)  # nothing collected behind our back
    freed = deferred.collect()
    assert freed >= 4000 and all(r() is None for r in refs)
    assert 0.0 < deferred.last_pause_s <= deferred.max_pause_s


def test_generations_rotate_and_idle_fallback(deferred) -> None:
    deferred.start()
    gens = []
    orig = gc.collect
    try:
        gc.collect = lambda generation=2: gens.append(generation) or 0  # type: ignore[assignment]
        for _ in range(4):
            deferred.collect()
        assert gens == [0, 1, 0, 2]
        assert deferred.collect_if_idle(3600.0) == 0 and len(gens) == 4
        deferred.collect_if_idle(0.0)
        assert len(gens) == 5
    finally:
        gc.collect = orig  # type: ignore[assignment]


def test_stop_restores_cpython_collection(deferred) -> None:
    deferred.start()
    deferred.stop()
    assert gc.isenabled() and gc.get_freeze_count() == 0 and not deferred.active
    assert deferred.collect() == 0  # inactive: a no-op
    ref = _cycle()
    gc.collect()
    assert ref() is None


def test_bad_settings_rejected() -> None:
    with pytest.raises(ValueError, match="young_every"):
        DeferredGc(young_every=0)
    with pytest.raises(ValueError, match="young_every"):
        DeferredGc(young_every=10, full_every=5)
