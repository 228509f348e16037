"""Port layer without ROS: file replay pacing, reader thread, reconnect on a loop:// port."""
from __future__ import annotations

import threading
from pathlib import Path

import pytest

from avalon_drivers.core.backoff import Backoff
from avalon_drivers.nodes.port import PortReader, ReplayPort, is_replay, open_port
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
    reader = PortReader(f"file://{target}", chunks.append, on_status=messages.append,
                        backoff=Backoff(initial_s=0.01, max_s=0.05))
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
