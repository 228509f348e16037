"""Port layer without ROS: file replay pacing, reader thread, reconnect, decode worker."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from avalon_drivers.core.backoff import Backoff
from avalon_drivers.core.port import ChunkWorker, PortReader, ReplayPort, is_replay, open_port
from rosutil import wait_until


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def _log(tmp_path: Path, n: int = 10) -> Path:
    path = tmp_path / "log.nmea"
    path.write_bytes(b"".join(b"$GPTXT,%d*00\r\n" % i for i in range(n)))
    return path


def test_replay_rate_releases_lines_on_the_replay_clock(tmp_path: Path) -> None:
    clock = FakeClock()
    port = ReplayPort(str(_log(tmp_path)), rate_hz=10.0, timeout_s=0.001, clock=clock)
    assert port.read() == b"$GPTXT,0*00\r\n"
    assert port.read() == b""  # next line due at +0.1 s
    clock.t += 0.35  # three more lines due
    assert port.read().count(b"\n") == 3
    clock.t += 10.0
    assert port.read().count(b"\n") == 6  # the rest
    assert port.read() == b"" and port.eof
    port.close()


def test_replay_start_delay_and_full_speed(tmp_path: Path) -> None:
    clock = FakeClock()
    port = ReplayPort(str(_log(tmp_path, 3)), rate_hz=0.0, timeout_s=0.001, start_delay_s=2.0, clock=clock)
    assert port.read() == b""
    clock.t += 2.0
    assert port.read(4096).count(b"\n") == 3
    assert port.read() == b"" and port.eof


def test_replay_loop_restarts(tmp_path: Path) -> None:
    port = ReplayPort(str(_log(tmp_path, 2)), rate_hz=0.0, loop=True)
    first = port.read(4096)
    assert port.read(4096) == b""  # rewound
    assert port.read(4096) == first and not port.eof


def test_open_port_urls(tmp_path: Path) -> None:
    assert is_replay("file:///x") and not is_replay("/dev/ttyUSB0")
    loop = open_port("loop://", timeout_s=0.01)
    loop.write(b"abc")
    assert loop.read(3) == b"abc"
    loop.close()
    with pytest.raises(ValueError, match="replay_rate_hz"):
        ReplayPort(str(_log(tmp_path)), rate_hz=-1.0)
    with pytest.raises(OSError):
        open_port("file:///nonexistent/log")


def test_reader_delivers_file_and_reports_end(tmp_path: Path) -> None:
    chunks: list[bytes] = []
    messages: list[str] = []
    reader = PortReader(f"file://{_log(tmp_path, 50)}", chunks.append, on_status=messages.append)
    reader.start()
    try:
        assert wait_until(lambda: reader.status.replay_done, 5.0)
    finally:
        reader.stop()
    assert b"".join(chunks).count(b"\n") == 50
    assert any("finished" in m for m in messages)


def test_reader_retries_missing_device_with_backoff(tmp_path: Path) -> None:
    target = tmp_path / "later.log"
    messages: list[str] = []
    chunks: list[bytes] = []
    reader = PortReader(
        f"file://{target}",
        chunks.append,
        on_status=messages.append,
        backoff=Backoff(initial_s=0.01, max_s=0.05),
    )
    reader.start()
    try:
        assert wait_until(lambda: reader.backoff.failures >= 2, 5.0)
        assert not reader.status.connected and "cannot open" in messages[0]
        target.write_bytes(b"$GPTXT,1*00\r\n")  # the device appears
        assert wait_until(lambda: reader.status.connected and chunks, 5.0)
    finally:
        reader.stop()
    assert reader.status.connects == 1 and reader.backoff.failures == 0


def test_reader_survives_a_raising_handler(tmp_path: Path) -> None:
    messages: list[str] = []
    calls = threading.Event()

    def bad(chunk: bytes) -> None:
        calls.set()
        raise RuntimeError("bug")

    reader = PortReader(f"file://{_log(tmp_path)}", bad, on_status=messages.append)
    reader.start()
    try:
        assert wait_until(lambda: reader.status.replay_done, 5.0)
    finally:
        reader.stop()
    assert calls.is_set() and any("RuntimeError" in m for m in messages)


def test_worker_hands_over_everything_in_order_in_batches() -> None:
    got: list[tuple[float, bytes]] = []
    sizes: list[int] = []
    gate = threading.Event()

    def handler(batch: list[tuple[float, bytes]]) -> None:
        gate.wait(5.0)  # hold the first batch so that the rest queues up
        got.extend(batch)
        sizes.append(len(batch))

    worker = ChunkWorker(handler, max_bytes=10_000)
    worker.start()
    try:
        for i in range(200):
            assert worker.put(float(i), b"%03d" % i)
        gate.set()
        assert wait_until(lambda: len(got) == 200, 5.0)
    finally:
        worker.stop()
    assert got == [(float(i), b"%03d" % i) for i in range(200)]
    assert len(sizes) < 200 and max(sizes) > 1  # queued chunks came as batches
    assert worker.queued_bytes == 0 and worker.dropped_bytes == 0


def test_worker_drops_beyond_its_bound_and_counts() -> None:
    release = threading.Event()
    got: list[bytes] = []
    worker = ChunkWorker(lambda batch: (release.wait(5.0), got.extend(c for _, c in batch)), max_bytes=100)
    worker.start()
    try:
        assert worker.put(0.0, b"x" * 10)  # taken by the (blocked) handler at once
        assert wait_until(lambda: worker.batches == 0 and worker._queue.empty(), 2.0)
        accepted = [worker.put(1.0, b"y" * 30) for _ in range(5)]
        assert accepted == [True, True, True, False, False]  # 10 + 3 * 30 <= 100
        assert worker.put(2.0, b"z" * 500) is False  # bigger than the bound with data waiting
        assert worker.dropped_chunks == 3 and worker.dropped_bytes == 560
        assert worker.as_dict()["queue_dropped_bytes"] == 560
        release.set()
        assert wait_until(lambda: worker.queued_bytes == 0, 5.0)
        assert worker.put(3.0, b"w" * 500)  # nothing waits: a big chunk is taken
        assert wait_until(lambda: worker.queued_bytes == 0, 5.0)
    finally:
        worker.stop()
    assert b"".join(got) == b"x" * 10 + b"y" * 90 + b"w" * 500


def test_worker_blocking_put_waits_for_room_and_loses_nothing() -> None:
    got: list[bytes] = []

    def slow(batch: list[tuple[float, bytes]]) -> None:
        got.extend(c for _, c in batch)
        time.sleep(0.01)

    worker = ChunkWorker(slow, max_bytes=64)
    worker.start()
    try:
        for i in range(100):
            assert worker.put(0.0, b"%04d" % i * 4, block=True)  # 16 bytes each
        assert wait_until(lambda: len(got) == 100, 10.0)
    finally:
        worker.stop()
    assert got == [b"%04d" % i * 4 for i in range(100)] and worker.dropped_chunks == 0


def test_worker_survives_a_raising_handler_and_stops() -> None:
    errors: list[str] = []
    seen: list[bytes] = []

    def handler(batch: list[tuple[float, bytes]]) -> None:
        seen.extend(c for _, c in batch)
        if b"bad" in seen[-1]:
            raise RuntimeError("bug")

    worker = ChunkWorker(handler, on_error=errors.append)
    worker.start()
    worker.put(0.0, b"bad")
    assert wait_until(lambda: errors, 5.0)
    worker.put(1.0, b"good")
    assert wait_until(lambda: seen[-1:] == [b"good"], 5.0)
    worker.stop()
    assert not worker.is_alive() and "RuntimeError: bug" in errors[0]
    with pytest.raises(ValueError, match="max_queue_bytes"):
        ChunkWorker(handler, max_bytes=0)
