"""The four driver nodes as real processes: replay, ptys, reconnect, servo timeout."""

from __future__ import annotations

import math
import os
import socket
import threading
import time
import tty
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from pynmeagps import NMEAReader
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, NavSatFix

from avalon_common.ros.conversions import imu_to_attitude
from avalon_common.ros.qos import COMMAND
from avalon_drivers.core.ais import AisDecoder
from avalon_drivers.core.encode import encode_gga, encode_vnymr
from avalon_drivers.core.maestro import DEFAULT_CALIBRATIONS, MaestroEmulator
from avalon_drivers.core.nmea import Fix, NmeaDecoder
from avalon_msgs.msg import ActuatorCommand, ActuatorState, AisReport, Wind
from datafiles import DATA
from rosutil import ROOT, Processes, ros_node, spin_until

# Exact counts need a lossless transport: the drivers run with publisher_qos:=reliable
# (reliable, deep history) and the listeners subscribe reliable with a deep queue too.
DEEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20000, reliability=ReliabilityPolicy.RELIABLE)
RELIABLE = ("publisher_qos:=reliable", "publisher_depth:=20000")
# The replug test listens best effort, like the stack, to the default SENSOR publishers.
LIVE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)


@pytest.fixture
def pty_pair():
    """(master fd, slave path) of a raw pty; the test writes device output to the master."""
    master, slave = os.openpty()
    tty.setraw(slave)
    tty.setraw(master)
    try:
        yield master, os.ttyname(slave)
    finally:
        os.close(master)
        os.close(slave)


def _run_node(procs: Processes, exe: str, *params: str) -> None:
    """Start an installed driver; ``params`` are "name:=value" strings.

    (rosutil's run_node hands the bash `scripts/avalon` to the Python interpreter, so the
    script is executed directly here.)
    """
    argv = [str(ROOT / "scripts" / "avalon"), "run", "avalon_drivers", exe, "--ros-args"]
    for p in params:
        argv += ["-p", p]
    procs.start(argv)


def _diag_values(msg: DiagnosticArray) -> dict[str, str]:
    """The key/values of the driver's ``<node>: serial`` status (empty when there is none)."""
    serial = [s for s in msg.status if s.name.endswith(": serial")]
    return {kv.key: kv.value for kv in serial[0].values} if serial else {}


KN = 1852.0 / 3600.0


def _valid_values(path: Path) -> tuple[list, list]:
    """Independent of the driver: (lat, lon) of every valid GLL and (angle rad, speed m/s)
    of every valid MWV (pynmeagps with its checksum check, status A, fields present)."""
    fixes, winds = [], []
    for line in path.read_bytes().splitlines():
        kind = line[3:6]
        if kind not in (b"GLL", b"MWV"):
            continue
        try:
            msg = NMEAReader.parse(line.strip())
        except Exception:  # noqa: BLE001 - refused = not valid
            continue
        if kind == b"GLL" and msg.status == "A" and isinstance(msg.lat, float):
            fixes.append(_key(msg.lat, msg.lon))
        if (
            kind == b"MWV"
            and msg.status == "A"
            and isinstance(msg.angle, float)
            and isinstance(msg.speed, float)
        ):
            factor = {"N": KN, "K": 1 / 3.6, "M": 1.0}[msg.speedu]
            key = _key(math.remainder(math.radians(msg.angle), 2 * math.pi), msg.speed * factor)
            winds.append((msg.reference, key))
    return fixes, winds


def _key(a: float, b: float) -> tuple[float, float]:
    """Values rounded far below the data's resolution, to compare across code paths."""
    return round(a, 9), round(b, 9)


def test_gps_replay_plaka_counts_fixes_and_winds(procs) -> None:
    """The whole plaka log through the node: it publishes exactly one gps/fix per valid GLL,
    one wind/apparent per valid apparent MWV (reference R) and one wind/true per valid true
    MWV (reference T) (its own counters, in diagnostics), and what the listener receives is
    that stream, in order: a topic named apparent carries apparent wind only.

    The replay runs ~5000 messages/s to the default SENSOR (best effort) publishers; on a
    loaded machine the DDS transport to a Python listener may drop some of them, so the
    exact count is the node's published count and the received messages must be an
    in-order subsequence of the expected ones (most of them). Exact end-to-end counts are
    checked over ptys below, with reliable publishers.
    """
    path = DATA / "nmea" / "signalk-plaka.log"
    want_fix, want_both = _valid_values(path)
    want_wind = [k for ref, k in want_both if ref == "R"]
    want_true = [k for ref, k in want_both if ref == "T"]
    n_gll, n_mwv, n_true = len(want_fix), len(want_wind), len(want_true)
    with ros_node("plaka_listener") as (node, ex):
        fixes, winds, trues, diags = [], [], [], []
        node.create_subscription(NavSatFix, "gps/fix", fixes.append, LIVE)
        node.create_subscription(Wind, "wind/apparent", winds.append, LIVE)
        node.create_subscription(Wind, "wind/true", trues.append, LIVE)
        node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, COMMAND)
        _run_node(
            procs,
            "gps_driver",
            f"port:=file://{path}",
            "replay_rate_hz:=10000.0",
            "diagnostics_period_s:=0.5",
            "replay_start_delay_s:=1.5",
        )
        done = lambda: any(_diag_values(d).get("replay_done") == "True" for d in diags)  # noqa: E731
        assert spin_until(ex, done, 30.0), "replay did not finish"
        spin_until(ex, lambda: len(fixes) >= n_gll and len(winds) >= n_mwv and len(trues) >= n_true, 2.0)
        final = [_diag_values(d) for d in diags if _diag_values(d).get("replay_done") == "True"][-1]
    assert n_gll > 7000 and n_mwv > 3500 and n_true > 3500
    assert int(final["published_fix"]) == n_gll
    assert int(final["published_wind"]) == n_mwv
    assert int(final["published_wind_true"]) == n_true
    assert int(final["published_vel"]) > 7000
    assert int(final["errors"]) == 0 and final["comment_lines"] == "0"
    assert _is_subsequence([_key(m.latitude, m.longitude) for m in fixes], want_fix)
    assert _is_subsequence([_key(m.angle, m.speed) for m in winds], want_wind)
    assert _is_subsequence([_key(m.angle, m.speed) for m in trues], want_true)
    # best effort at 10,000 lines/s: the share this process takes in depends on the machine's load
    # (the exact counts are the driver's own, above): a good share, not all
    assert len(fixes) > n_gll // 4 and len(winds) > n_mwv // 4 and len(trues) > n_true // 4
    assert {w.reference for w in winds} == {Wind.REFERENCE_APPARENT}
    assert {w.reference for w in trues} == {Wind.REFERENCE_TRUE}


def _is_subsequence(got: list, want: list) -> bool:
    it = iter(want)
    return all(any(g == w for w in it) for g in got)


def _write_slowly(master: int, data: bytes, chunk: int = 512, pause_s: float = 0.002) -> None:
    for i in range(0, len(data), chunk):
        os.write(master, data[i : i + chunk])
        time.sleep(pause_s)


def test_gps_over_pty_with_binary_noise(procs, pty_pair) -> None:
    master, slave = pty_pair
    nmea = (DATA / "nmea" / "signalk-gps.log").read_bytes()[:60_000]
    ubx = (DATA / "nmea" / "gpsd-ublox-neo-m8n.log").read_bytes()
    # Real log with real UBX binary between every 40 lines.
    lines = nmea.split(b"\n")
    stream = b"".join(
        b"\n".join(lines[i : i + 40]) + b"\n" + ubx[300 + i % 1000 : 700 + i % 1000]
        for i in range(0, len(lines), 40)
    )
    decoder = NmeaDecoder()
    expected, last_t = [], math.nan
    for s in decoder.feed(stream):
        if isinstance(s, Fix) and s.time_utc_s != last_t:  # the node's one fix per epoch
            expected.append(s)
            last_t = s.time_utc_s
    with ros_node("pty_listener") as (node, ex):
        fixes, diags = [], []
        node.create_subscription(NavSatFix, "gps/fix", fixes.append, DEEP)
        node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, COMMAND)
        _run_node(
            procs, "gps_driver", f"port:={slave}", "baudrate:=115200", "diagnostics_period_s:=0.2", *RELIABLE
        )
        connected = lambda: any(_diag_values(d).get("connected") == "True" for d in diags)  # noqa: E731
        assert spin_until(ex, connected, 15.0)
        threading.Thread(target=_write_slowly, args=(master, stream), daemon=True).start()
        assert spin_until(ex, lambda: len(fixes) >= len(expected), 20.0), (len(fixes), len(expected))
    assert len(fixes) == len(expected) > 150
    for got, want in zip(fixes, expected, strict=False):
        assert got.latitude == want.lat_deg and got.longitude == want.lon_deg


def test_ais_over_pty_contacts_and_own_ship_apart(procs, pty_pair) -> None:
    master, slave = pty_pair
    data = (DATA / "ais" / "signalk-nais300-merrimac.log").read_bytes()
    core = AisDecoder().feed(data, 0.0)
    contacts = [r for r in core if not r.own_ship]
    own = [r for r in core if r.own_ship]
    with ros_node("ais_listener") as (node, ex):
        reports, owns, diags = [], [], []
        node.create_subscription(AisReport, "ais/report", reports.append, DEEP)
        node.create_subscription(AisReport, "ais/own_ship", owns.append, DEEP)
        node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, COMMAND)
        _run_node(procs, "ais_driver", f"port:={slave}", "diagnostics_period_s:=0.2", *RELIABLE)
        assert spin_until(ex, lambda: any(_diag_values(d).get("connected") == "True" for d in diags), 15.0)
        threading.Thread(target=_write_slowly, args=(master, data), daemon=True).start()
        assert spin_until(ex, lambda: len(reports) >= len(contacts) and len(owns) >= len(own), 20.0)
    assert [r.mmsi for r in reports] == [r.mmsi for r in contacts]
    assert [r.mmsi for r in owns] == [r.mmsi for r in own] and all(r.own_ship for r in owns)
    assert not {r.mmsi for r in owns} & {r.mmsi for r in reports}
    first = next(r for r in contacts if r.has_position)
    got = next(m for m in reports if m.mmsi == first.mmsi and m.has_position)
    assert got.latitude == first.lat_deg and got.sog == first.sog_mps
    assert any(m.msg_type == 5 and m.name for m in reports)


def _position_report_lines() -> list[bytes]:
    """Single-part !AIVDM lines of the SignalK captures that decode to one contact report."""
    out = []
    for name in ("signalk-nais300-merrimac.log", "signalk-nais400-merrimac.log"):
        for line in (DATA / "ais" / name).read_bytes().splitlines():
            if line.startswith(b"!AIVDM,1,1,") and len(AisDecoder().feed(line + b"\r\n", 0.0)) == 1:
                out.append(line.strip() + b"\r\n")
    return out


def _write_all(master: int, data: bytes) -> None:
    """Blocking writes as fast as the pty takes them (a burst, no pauses)."""
    view = memoryview(data)
    while view:
        view = view[os.write(master, view) :]


@pytest.mark.parametrize("fast", ["true", "false"])
def test_ais_burst_over_pty_loses_nothing(procs, pty_pair, fast: str) -> None:
    """2,000 position reports written in one burst: every one arrives as ais/report, in
    order, with the values the core decodes (both publishing paths); the decode queue
    dropped nothing."""
    master, slave = pty_pair
    lines = _position_report_lines()
    burst = [lines[i % len(lines)] for i in range(2000)]
    expected = AisDecoder().feed(b"".join(burst), 0.0)
    assert len(expected) == 2000
    with ros_node("ais_burst_listener") as (node, ex):
        reports, diags = [], []
        node.create_subscription(AisReport, "ais/report", reports.append, DEEP)
        # this driver's diagnostics only (by its port), whatever else shares the domain
        node.create_subscription(
            DiagnosticArray,
            "/diagnostics",
            lambda m: diags.append(m) if m.status[0].hardware_id == slave else None,
            COMMAND,
        )
        _run_node(
            procs,
            "ais_driver",
            f"port:={slave}",
            "diagnostics_period_s:=0.2",
            f"fast_publish:={fast}",
            *RELIABLE,
        )
        assert spin_until(ex, lambda: any(_diag_values(d).get("connected") == "True" for d in diags), 15.0)
        assert spin_until(ex, lambda: node.count_publishers("ais/report") > 0, 10.0)
        writer = threading.Thread(target=_write_all, args=(master, b"".join(burst)), daemon=True)
        writer.start()
        assert spin_until(ex, lambda: len(reports) >= 2000, 30.0), len(reports)
        n_diag = len(diags)
        assert spin_until(ex, lambda: len(diags) > n_diag + 1, 5.0)  # counters after the burst
        spin_until(ex, lambda: False, 0.3)  # nothing beyond the burst either
        final = _diag_values(diags[-1])
    assert len(reports) == 2000
    assert final["fast_publish"] == ("True" if fast == "true" else "False"), final
    assert final["published_report"] == "2000" and final["queue_dropped_bytes"] == "0"
    assert [m.mmsi for m in reports] == [r.mmsi for r in expected]
    same = lambda a, b: a == b or (math.isnan(a) and math.isnan(b))  # noqa: E731 - NaN: not available
    for got, want in zip(reports, expected, strict=False):
        assert same(got.latitude, want.lat_deg) and same(got.longitude, want.lon_deg)
        assert same(got.sog, want.sog_mps) and same(got.heading, want.heading_rad)
        assert got.msg_type == want.msg_type and got.nav_status == want.nav_status
    assert sum(m.has_position for m in reports) > 1500


def test_imu_over_pty_vectornav(procs, pty_pair) -> None:
    master, slave = pty_pair
    samples = [(0.1 * i % 6.28, 0.02 * (i % 10), -0.03 * (i % 7)) for i in range(200)]
    stream = b"".join(encode_vnymr(h, p, r, gyro_rad_s=(0.01, 0.02, 0.05)) for h, p, r in samples)
    with ros_node("imu_listener") as (node, ex):
        got, diags = [], []
        node.create_subscription(Imu, "imu/data", got.append, DEEP)
        node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, COMMAND)
        _run_node(
            procs,
            "imu_driver",
            f"port:={slave}",
            "diagnostics_period_s:=0.2",
            "orientation_variance:=0.001",
            *RELIABLE,
        )
        assert spin_until(ex, lambda: any(_diag_values(d).get("connected") == "True" for d in diags), 15.0)
        threading.Thread(target=_write_slowly, args=(master, stream), daemon=True).start()
        assert spin_until(ex, lambda: len(got) >= len(samples), 20.0)
    assert len(got) == len(samples)
    for msg, (h, p, r) in zip(got, samples, strict=False):
        att = imu_to_attitude(msg)
        assert abs(math.remainder(att.heading - h, 2 * math.pi)) < 1e-4
        assert att.pitch == pytest.approx(p, abs=1e-4) and att.roll == pytest.approx(r, abs=1e-4)
        assert att.yaw_rate == pytest.approx(0.05)
        assert msg.orientation_covariance[0] == 0.001
    assert got[0].linear_acceleration.z == pytest.approx(9.80665, abs=1e-3)  # FLU: up at rest


class _GgaServer:
    """TCP NMEA source on a fixed port that can be closed and reopened (unplug/replug)."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.accepted_at: list[float] = []
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._server: socket.socket | None = None

    def open(self) -> None:
        self._stop.clear()
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(("127.0.0.1", self.port))
        srv.listen(1)
        srv.settimeout(0.05)
        self._server = srv
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        assert self._server is not None
        conn = None
        t = 0.0
        while not self._stop.is_set():
            if conn is None:
                try:
                    conn, _ = self._server.accept()
                    self.accepted_at.append(time.monotonic())
                except (TimeoutError, OSError):
                    continue
            try:
                t += 1.0
                conn.sendall(encode_gga(47.0 + t * 1e-5, 8.0, 1.0, t))
            except OSError:
                conn = None
            time.sleep(0.02)
        if conn is not None:
            conn.close()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._server is not None:
            self._server.close()


def test_socket_unplug_replug_reconnects_within_2s(procs) -> None:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    server = _GgaServer(port)
    server.open()
    try:
        with ros_node("replug_listener") as (node, ex):
            fixes = []
            node.create_subscription(NavSatFix, "gps/fix", fixes.append, LIVE)
            _run_node(procs, "gps_driver", f"port:=socket://127.0.0.1:{port}")
            assert spin_until(ex, lambda: len(fixes) > 5, 15.0)
            server.close()  # unplug: connection and listener gone
            spin_until(ex, lambda: False, 0.8)
            before = len(fixes)
            server.open()  # replug
            reopened = time.monotonic()
            assert spin_until(ex, lambda: len(server.accepted_at) >= 2, 3.0)
            assert server.accepted_at[1] - reopened < 2.0
            assert spin_until(ex, lambda: len(fixes) > before + 5, 5.0)  # data flows again
    finally:
        server.close()


def _serve_maestro(master: int, emu: MaestroEmulator, stop: threading.Event) -> None:
    """The device side of the pty: bytes in -> emulator -> replies out; servos move."""
    os.set_blocking(master, False)
    last = time.monotonic()
    while not stop.is_set():
        try:
            data = os.read(master, 256)
        except BlockingIOError:
            data = b""
        except OSError:
            return
        now = time.monotonic()
        emu.advance(now - last)
        last = now
        if data:
            reply = emu.feed(data)
            if reply:
                os.write(master, reply)
        else:
            time.sleep(0.002)


def test_servo_driver_commands_feedback_and_timeout(procs, pty_pair) -> None:
    master, slave = pty_pair
    emu = MaestroEmulator(channels=6, rate_us_per_s=4000.0)
    stop = threading.Event()
    threading.Thread(target=_serve_maestro, args=(master, emu, stop), daemon=True).start()
    cal = DEFAULT_CALIBRATIONS
    try:
        with ros_node("servo_test") as (node, ex):
            states: list[ActuatorState] = []
            node.create_subscription(ActuatorState, "actuators/state", states.append, LIVE)
            pub = node.create_publisher(ActuatorCommand, "control/actuators", COMMAND)
            _run_node(
                procs,
                "servo_driver",
                f"port:={slave}",
                "rate_hz:=25.0",
                "command_timeout_s:=1.0",
                "sail_eased_rad:=1.2",
            )
            cmd = ActuatorCommand(rudder_left=0.2, rudder_right=0.25, sail=-0.5)

            def commanded() -> bool:
                pub.publish(cmd)
                return (
                    bool(states)
                    and not states[-1].failsafe_active
                    and abs(states[-1].sail - cmd.sail) < 0.01
                    and abs(states[-1].rudder_left - 0.2) < 0.01
                )

            assert spin_until(ex, commanded, 20.0)
            assert emu.target_us(cal["rudder_left"].channel) == pytest.approx(
                cal["rudder_left"].angle_to_us(0.2), abs=0.25
            )
            assert emu.target_us(cal["rudder_right"].channel) == pytest.approx(
                cal["rudder_right"].angle_to_us(0.25), abs=0.25
            )
            assert emu.target_us(cal["sail"].channel) == pytest.approx(
                cal["sail"].angle_to_us(-0.5), abs=0.25
            )
            s = states[-1]
            assert s.rudder_right == pytest.approx(0.25, abs=0.01) and s.sail_target == pytest.approx(
                -0.5, abs=1e-3
            )
            # Commands stop: after the 1 s timeout the safe position, reported by the feedback.
            t_stop = time.monotonic()
            n0 = len(states)
            assert spin_until(ex, lambda: len(states) > n0 and states[-1].failsafe_active, 5.0)
            assert time.monotonic() - t_stop > 0.8
            assert spin_until(ex, lambda: abs(states[-1].sail + 1.2) < 0.01, 5.0)
            s = states[-1]
            assert s.failsafe_active and s.rudder_left == pytest.approx(0.0, abs=0.01)
            assert s.rudder_right == pytest.approx(0.0, abs=0.01)
            assert emu.target_us(cal["sail"].channel) == pytest.approx(
                cal["sail"].angle_to_us(-1.2), abs=0.25
            )
            assert emu.target_us(cal["rudder_left"].channel) == 1500
            # Commands again: failsafe clears.
            assert spin_until(ex, commanded, 5.0)
    finally:
        stop.set()
