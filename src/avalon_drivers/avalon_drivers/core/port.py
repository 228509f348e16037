"""Port layer of the drivers: pyserial URLs, file replay, a reader thread with reconnect.

`open_port(url)` accepts everything
``serial.serial_for_url`` does (``/dev/ttyUSB0``, ``socket://host:port``, ``rfc2217://``,
``loop://``) plus ``file://PATH`` for replaying a log at ``replay_rate_hz`` lines per second
(0 = as fast as the reader takes them).

`PortReader` owns the port in a background thread: it reads chunks and hands them to a
callback, and when the port fails (device unplugged, socket or pty closed) it closes it
and reopens with `backoff.Backoff`, reporting each transition through ``on_status``.

`ChunkWorker` decouples reading from decoding: the reader's callback only queues the chunk
(with its reception time) and a second thread decodes whole batches. A busy port (a pty
buffers only ~20 kB, a UART far less) is then drained even while the decoder is busy, so
a burst is queued instead of overrunning the device side; the queue is bounded and what
does not fit is dropped and counted.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import serial

from .backoff import Backoff

FILE_SCHEME = "file://"


class PortLike(Protocol):
    """What the drivers need from an open port."""

    def read(self, size: int = 1) -> bytes: ...

    def write(self, data: bytes) -> int | None: ...

    def close(self) -> None: ...


class ReplayPort:
    """A log file that behaves like a read-only port.

    With ``rate_hz`` > 0 whole lines are released at that rate (``read`` waits at most
    ``timeout_s`` for the next one); with 0 the file is returned in chunks as fast as read.
    ``eof`` turns true once everything was returned; ``loop`` restarts from the beginning.
    Nothing is returned for the first ``start_delay_s`` seconds (lets subscribers connect).
    """

    def __init__(
        self,
        path: str,
        rate_hz: float = 0.0,
        timeout_s: float = 0.01,
        loop: bool = False,
        start_delay_s: float = 0.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if rate_hz < 0.0:
            raise ValueError(f"replay_rate_hz must be >= 0, got {rate_hz}")
        self._fh = open(path, "rb")  # noqa: SIM115 - closed in close()
        self.path = path
        self.rate_hz = float(rate_hz)
        self.timeout_s = float(timeout_s)
        self.loop = bool(loop)
        self.eof = False
        self._clock = clock
        self._start_t = clock() + max(0.0, float(start_delay_s))
        self._next_t = self._start_t

    def read(self, size: int = 4096) -> bytes:
        """Next bytes of the file (possibly empty while waiting for the replay clock)."""
        if self.eof:
            time.sleep(self.timeout_s)
            return b""
        if self.rate_hz == 0.0:
            wait = self._start_t - self._clock()
            if wait > 0.0:
                time.sleep(min(self.timeout_s, wait))
                return b""
            data = self._fh.read(size)
            if not data:
                return self._at_end()
            return data
        now = self._clock()
        if now < self._next_t:
            time.sleep(min(self.timeout_s, self._next_t - now))
            now = self._clock()
            if now < self._next_t:
                return b""
        # Release every line that is due by now (catching up after a slow consumer).
        due = max(1, int((now - self._next_t) * self.rate_hz) + 1)
        out = bytearray()
        for _ in range(due):
            line = self._fh.readline()
            if not line:
                break
            out += line
            self._next_t += 1.0 / self.rate_hz
            if len(out) >= size:
                break
        if not out:
            return self._at_end()
        return bytes(out)

    def _at_end(self) -> bytes:
        if self.loop:
            self._fh.seek(0)
            return b""
        self.eof = True
        return b""

    def write(self, data: bytes) -> int:
        """Replay files are read-only: writes are discarded."""
        return len(data)

    def close(self) -> None:
        """Close the file."""
        self._fh.close()


def is_replay(url: str) -> bool:
    """True for ``file://`` replay URLs."""
    return url.startswith(FILE_SCHEME)


def open_port(
    url: str,
    baudrate: int = 4800,
    timeout_s: float = 0.01,
    replay_rate_hz: float = 0.0,
    replay_loop: bool = False,
    replay_start_delay_s: float = 0.0,
) -> PortLike:
    """Open ``url`` (pyserial URL or ``file://PATH``); raises OSError/SerialException."""
    if is_replay(url):
        return ReplayPort(
            url[len(FILE_SCHEME) :], replay_rate_hz, timeout_s, replay_loop, replay_start_delay_s
        )
    return serial.serial_for_url(url, baudrate=baudrate, timeout=timeout_s, write_timeout=1.0)


@dataclass
class PortStatus:
    """Connection state and statistics of a `PortReader`, for diagnostics."""

    url: str
    connected: bool = False
    connects: int = 0
    disconnects: int = 0
    bytes_read: int = 0
    last_error: str = ""
    replay_done: bool = False
    last_data_monotonic_s: float = field(default=-1.0)

    def as_dict(self) -> dict[str, str | int | bool]:
        """Key/values for diagnostics."""
        return {
            "url": self.url,
            "connected": self.connected,
            "connects": self.connects,
            "disconnects": self.disconnects,
            "bytes_read": self.bytes_read,
            "last_error": self.last_error,
            "replay_done": self.replay_done,
        }


class PortReader(threading.Thread):
    """Background reader: open, read chunks into ``on_data``, reconnect on failure.

    Args:
        url, baudrate, replay_rate_hz, replay_loop, replay_start_delay_s: see `open_port`.
        on_data: called in this thread with each chunk read (never empty).
        on_status: called with a one-line message on connect / disconnect / failures.
        backoff: reconnect policy (default 0.1 s doubling to 1 s).
        read_size: bytes per read; read_timeout_s: longest wait of one read (latency).
    """

    def __init__(
        self,
        url: str,
        on_data: Callable[[bytes], None],
        baudrate: int = 4800,
        replay_rate_hz: float = 0.0,
        replay_loop: bool = False,
        replay_start_delay_s: float = 0.0,
        on_status: Callable[[str], None] | None = None,
        backoff: Backoff | None = None,
        read_size: int = 4096,
        read_timeout_s: float = 0.01,
    ) -> None:
        super().__init__(name=f"port-reader {url}", daemon=True)
        self.url = url
        self.baudrate = int(baudrate)
        self.replay_rate_hz = float(replay_rate_hz)
        self.replay_loop = bool(replay_loop)
        self.replay_start_delay_s = float(replay_start_delay_s)
        self.on_data = on_data
        self.on_status = on_status or (lambda message: None)
        self.backoff = backoff or Backoff()
        self.read_size = int(read_size)
        self.read_timeout_s = float(read_timeout_s)
        self.status = PortStatus(url)
        self._stop_event = threading.Event()
        self._port: PortLike | None = None
        self._failed_once = False

    def stop(self, join_timeout_s: float = 2.0) -> None:
        """Ask the thread to finish, close the port and wait for it."""
        self._stop_event.set()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(join_timeout_s)

    def run(self) -> None:
        while not self._stop_event.is_set():
            if self._port is None and not self._try_open():
                continue
            assert self._port is not None
            try:
                data = self._port.read(self.read_size)
            except Exception as exc:  # noqa: BLE001 - any port failure means reconnect
                self._drop(f"read failed: {exc}")
                continue
            if data:
                self.status.bytes_read += len(data)
                self.status.last_data_monotonic_s = time.monotonic()
                try:
                    self.on_data(data)
                except Exception as exc:  # noqa: BLE001 - never let a bug kill the reader
                    self.on_status(f"data handler raised {type(exc).__name__}: {exc}")
            elif isinstance(self._port, ReplayPort) and self._port.eof and not self.status.replay_done:
                self.status.replay_done = True
                self.on_status(f"replay of {self._port.path} finished")
        self._close()

    def _try_open(self) -> bool:
        now = time.monotonic()
        if not self.backoff.ready(now):
            self._stop_event.wait(min(0.05, max(0.0, self.backoff.next_attempt_s - now)))
            return False
        try:
            self._port = open_port(
                self.url,
                self.baudrate,
                self.read_timeout_s,
                self.replay_rate_hz,
                self.replay_loop,
                self.replay_start_delay_s,
            )
        except Exception as exc:  # noqa: BLE001 - OSError, SerialException, ValueError...
            delay = self.backoff.failure(now) - now
            self.status.last_error = str(exc)
            if not self._failed_once:
                self.on_status(f"cannot open {self.url}: {exc}; retrying (back-off {delay:.2f} s)")
                self._failed_once = True
            return False
        self.backoff.success()
        self._failed_once = False
        self.status.connected = True
        self.status.connects += 1
        self.on_status(f"connected to {self.url}")
        return True

    def _drop(self, reason: str) -> None:
        self._close()
        self.status.connected = False
        self.status.disconnects += 1
        self.status.last_error = reason
        delay = self.backoff.failure(time.monotonic()) - time.monotonic()
        self.on_status(f"lost {self.url} ({reason}); reconnecting (back-off {max(0.0, delay):.2f} s)")

    def _close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except Exception:  # noqa: BLE001 - closing a dead port may fail; nothing to do
                pass


class ChunkWorker(threading.Thread):
    """Decoding thread fed with ``(t_s, chunk)`` by `put` (any thread, never blocks).

    ``handler(batch)`` runs in this thread with every chunk queued since the last call, in
    order (a list of ``(t_s, chunk)``); an exception in it is reported through ``on_error``
    and the worker carries on. At most ``max_bytes`` may wait (a single bigger chunk is
    taken when nothing waits): beyond that `put` either drops the chunk, counted in
    ``dropped_bytes`` / ``dropped_chunks`` (a live device cannot be paused: a decoder that
    cannot keep up loses data visibly, memory stays bounded), or with ``block=True`` waits
    for room (file replay: lossless flow control).
    """

    def __init__(
        self,
        handler: Callable[[list[tuple[float, bytes]]], None],
        max_bytes: int = 4_000_000,
        on_error: Callable[[str], None] | None = None,
        name: str = "chunk-worker",
    ) -> None:
        super().__init__(name=name, daemon=True)
        if max_bytes < 1:
            raise ValueError(f"max_queue_bytes must be >= 1, got {max_bytes}")
        self.handler = handler
        self.max_bytes = int(max_bytes)
        self.on_error = on_error or (lambda message: None)
        self._queue: queue.SimpleQueue[tuple[float, bytes] | None] = queue.SimpleQueue()
        # Each counter has one writer thread (put side / worker side): no lock needed.
        self.bytes_in = 0
        self.bytes_out = 0
        self.dropped_bytes = 0
        self.dropped_chunks = 0
        self.batches = 0
        self._stop_event = threading.Event()
        self._room = threading.Event()  # set by the worker after each batch (blocking put)

    @property
    def queued_bytes(self) -> int:
        """Bytes queued and not yet handled."""
        return self.bytes_in - self.bytes_out

    def put(self, t_s: float, chunk: bytes, block: bool = False) -> bool:
        """Queue ``chunk`` received at ``t_s``. When the queue is full: without ``block`` drop
        it (counted) and return False; with ``block`` wait for room (False if stopped)."""
        size = len(chunk)
        while 0 < self.bytes_in - self.bytes_out and self.bytes_in - self.bytes_out + size > self.max_bytes:
            if not block:
                self.dropped_bytes += size
                self.dropped_chunks += 1
                return False
            if self._stop_event.is_set():
                return False
            self._room.clear()
            if self.bytes_in - self.bytes_out + size <= self.max_bytes:
                break
            self._room.wait(0.05)
        self.bytes_in += size
        self._queue.put((t_s, chunk))
        return True

    def stop(self, join_timeout_s: float = 2.0) -> None:
        """Finish the current batch and end the thread (queued chunks are discarded)."""
        self._stop_event.set()
        self._queue.put(None)
        if self.is_alive() and threading.current_thread() is not self:
            self.join(join_timeout_s)

    def run(self) -> None:
        get, get_nowait = self._queue.get, self._queue.get_nowait
        while not self._stop_event.is_set():
            item = get()
            if item is None:
                continue
            batch = [item]
            try:
                while len(batch) < 10_000:
                    nxt = get_nowait()
                    if nxt is None:
                        break
                    batch.append(nxt)
            except queue.Empty:
                pass
            try:
                self.handler(batch)
            except Exception as exc:  # noqa: BLE001 - never let a bug kill the decoder
                self.on_error(f"decoder raised {type(exc).__name__}: {exc}")
            self.bytes_out += sum(len(chunk) for _, chunk in batch)
            self.batches += 1
            self._room.set()

    def as_dict(self) -> dict[str, int]:
        """Key/values for diagnostics."""
        return {
            "queue_bytes": self.queued_bytes,
            "queue_dropped_bytes": self.dropped_bytes,
            "queue_dropped_chunks": self.dropped_chunks,
        }
