"""Shared parts of the line-oriented sensor drivers (gps, imu, ais): port, counters, diagnostics."""

from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from avalon_common.ros.conversions import from_stamp
from avalon_common.ros.diagnostics import status
from avalon_common.ros.node import AvalonNode
from avalon_common.ros.qos import SENSOR

from ..core.backoff import DEFAULT_MAX_S, Backoff
from ..core.framing import DEFAULT_MAX_LINE_LEN, Counters, LineFramer
from ..core.port import ChunkWorker, PortReader, is_replay

PORT_FIXED = "the port is opened at start-up"
REPLAY_FIXED = "the replay is paced as the file is opened, at start-up"
PUBLISHERS_FIXED = "the publishers are created with their QoS at start-up"
#: What every line driver applies at run time (the other port parameters are read-only).
LINE_DRIVER_LIVE = (
    "accept_missing_checksum",
    "max_line_len",
    "max_queue_bytes",
    "reconnect_max_s",
    "stale_after_s",
)


class LineDriverNode(AvalonNode):
    """Base node: declares the port parameters, runs a `PortReader`, reports the port in the
    ``<node>: serial`` diagnostics task (hardware_id = the port URL).

    Two threads besides the executor: the `PortReader` only reads the port and queues each
    chunk with its reception time; a `ChunkWorker` frames and decodes the queued chunks in
    batches and calls `handle_sentence(sentence, t_s)` for each sentence (publishing from
    there is fine in rclpy). A slow decode therefore never stalls the port. ``t_s`` is the
    node clock when the chunk was read (sim time under ``use_sim_time``). Subclasses create
    their data publishers with ``self.sensor_qos`` (SENSOR unless ``publisher_qos`` is
    'reliable').
    """

    def __init__(
        self,
        name: str,
        default_port: str,
        default_baudrate: int,
        counters: Counters | None = None,
        vectornav: bool = False,
    ) -> None:
        super().__init__(name)
        self.port_url: str = self.declare(
            "port",
            default_port,
            "pyserial URL (/dev/ttyUSB0, socket://host:port, rfc2217://, "
            "loop://) or file://PATH to replay a log",
            read_only=PORT_FIXED,
        )
        baudrate = self.declare(
            "baudrate", default_baudrate, "serial baud rate", (50, 4_000_000), read_only=PORT_FIXED
        )
        replay_rate = self.declare(
            "replay_rate_hz",
            0.0,
            "file:// replay: lines per second, 0 = as fast as possible",
            (0.0, 1e7),
            read_only=REPLAY_FIXED,
        )
        replay_loop = self.declare(
            "replay_loop", False, "file:// replay: start again at the end", read_only=REPLAY_FIXED
        )
        replay_delay = self.declare(
            "replay_start_delay_s",
            0.0,
            "file:// replay: wait this long before the first line, s",
            (0.0, 3600.0),
            read_only=REPLAY_FIXED,
        )
        accept_missing = self.declare(
            "accept_missing_checksum", False, "accept sentences without *HH (counted in missing_checksum)"
        )
        max_line = self.declare(
            "max_line_len",
            DEFAULT_MAX_LINE_LEN,
            "longest sentence in bytes; longer ones are dropped",
            (16, 65536),
        )
        backoff_max = self.declare(
            "reconnect_max_s", DEFAULT_MAX_S, "longest wait between reconnect attempts, s", (0.05, 60.0)
        )
        self._diag_period = self.declare(
            "diagnostics_period_s",
            1.0,
            "diagnostics publishing period, s",
            (0.1, 60.0),
            read_only="the diagnostics timer is created at start-up",
        )
        qos_name = self.declare(
            "publisher_qos",
            "sensor",
            "'sensor' (best effort, keep last 5: live data) or 'reliable' "
            "(reliable, keep last publisher_depth: lossless replays)",
            read_only=PUBLISHERS_FIXED,
        )
        depth = self.declare(
            "publisher_depth",
            1000,
            "history depth of 'reliable' publishers",
            (1, 100000),
            read_only=PUBLISHERS_FIXED,
        )
        max_queue = self.declare(
            "max_queue_bytes",
            4_000_000,
            "bytes read but not decoded yet; a chunk beyond this is dropped (counted as queue_dropped_bytes)",
            (4096, 1 << 30),
        )
        if qos_name == "sensor":
            self.sensor_qos = SENSOR
        elif qos_name == "reliable":
            self.sensor_qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=depth,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.VOLATILE,
            )
        else:
            raise ValueError(f"parameter publisher_qos must be 'sensor' or 'reliable', got {qos_name!r}")
        self._stale_s = self.declare(
            "stale_after_s", 3.0, "diagnostics warn when no valid sample came for this long, s", (0.1, 3600.0)
        )
        self.counters = counters if counters is not None else Counters()
        self.framer = LineFramer(
            max_line_len=max_line,
            accept_missing_checksum=accept_missing,
            vectornav=vectornav,
            comment_prefix=b"#" if is_replay(self.port_url) else None,
            counters=self.counters,
        )
        self._last_output_monotonic = -1.0
        self.diagnostics.hardware_id = self.port_url
        self.diagnostics.set_period(self._diag_period)
        self.diagnostics.add(self._serial_status)
        self._clock = self.get_clock()
        # A replay file can wait for the decoder (lossless); a live port cannot be paused.
        self._block_when_full = is_replay(self.port_url)
        self.worker = ChunkWorker(
            self._decode_batch, max_bytes=max_queue, on_error=self._on_status, name=f"decoder {self.port_url}"
        )
        self.reader = PortReader(
            self.port_url,
            self._on_data,
            baudrate=baudrate,
            replay_rate_hz=replay_rate,
            replay_loop=replay_loop,
            replay_start_delay_s=replay_delay,
            on_status=self._on_status,
            read_size=16384,
            backoff=Backoff(initial_s=min(0.1, backoff_max), max_s=backoff_max),
        )
        self.on_parameters(self._apply_port_parameters, LINE_DRIVER_LIVE)

    def _apply_port_parameters(self, changed: dict[str, Any]) -> None:
        """The framer's, decoder queue's, reconnect and staleness settings, at once."""
        if "accept_missing_checksum" in changed:
            self.framer.accept_missing_checksum = bool(changed["accept_missing_checksum"])
        if "max_line_len" in changed:
            self.framer.max_line_len = int(changed["max_line_len"])
        if "max_queue_bytes" in changed:
            self.worker.max_bytes = int(changed["max_queue_bytes"])
        if "reconnect_max_s" in changed:
            max_s = float(changed["reconnect_max_s"])
            self.reader.backoff = Backoff(initial_s=min(0.1, max_s), max_s=max_s)
        if "stale_after_s" in changed:
            self._stale_s = float(changed["stale_after_s"])

    def start(self) -> None:
        """Start decoding and reading (call at the end of the subclass constructor)."""
        self.worker.start()
        self.reader.start()

    def now_s(self) -> float:
        """Node clock in seconds (sim time under use_sim_time)."""
        return from_stamp(self.get_clock().now().to_msg())

    def handle_sentence(self, sentence: bytes, t_s: float) -> int:
        """Decode and publish one framed sentence; return the number of messages published."""
        raise NotImplementedError

    def extra_diagnostics(self) -> dict[str, Any]:
        """Driver-specific key/values added to the diagnostics status."""
        return {}

    def _on_data(self, chunk: bytes) -> None:
        # Reader thread: stamp and queue only, so the port is drained at once.
        self.worker.put(self._clock.now().nanoseconds * 1e-9, chunk, block=self._block_when_full)

    def _decode_batch(self, batch: list[tuple[float, bytes]]) -> None:
        # Decoder thread (ChunkWorker).
        feed, handle = self.framer.feed, self.handle_sentence
        outputs = 0
        for t_s, chunk in batch:
            for sentence in feed(chunk):
                outputs += handle(sentence, t_s)
        if outputs:
            self._last_output_monotonic = time.monotonic()

    def _on_status(self, message: str) -> None:
        self.get_logger().info(message)

    def _serial_status(self) -> DiagnosticStatus:
        """The ``serial`` task: port state, reader/decoder counters and the driver's own."""
        status_ = self.reader.status
        # A replay is finished once the decoder has also handled everything read.
        replay_done = status_.replay_done and self.worker.queued_bytes == 0
        level, message = DiagnosticStatus.OK, "receiving"
        age = time.monotonic() - self._last_output_monotonic if self._last_output_monotonic >= 0 else None
        if not status_.connected:
            level, message = DiagnosticStatus.ERROR, f"disconnected: {status_.last_error or 'not opened yet'}"
        elif replay_done:
            level, message = DiagnosticStatus.OK, "replay finished"
        elif age is None or age > self._stale_s:
            level, message = DiagnosticStatus.WARN, "connected, no valid data"
        values = {
            **status_.as_dict(),
            **self.worker.as_dict(),
            **self.counters.as_dict(),
            **self.extra_diagnostics(),
        }
        values["replay_done"] = replay_done
        return status("serial", level, message, values)

    def destroy_node(self) -> None:
        """Stop the reader and decoder threads before the node goes."""
        self.reader.stop()
        self.worker.stop()
        super().destroy_node()
