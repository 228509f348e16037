"""`avalon topic list|echo|hz|pub` and the generic YAML printer/filler behind them."""

from __future__ import annotations

import importlib
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from avalon_common.ros.qos import COMMAND, LATCHED, SENSOR
from avalon_tools.core.echo import (
    MessageFieldError,
    csv_header,
    get_field,
    message_to_csv,
    message_to_yaml,
    set_message_fields,
)
from avalon_tools.core.rates import RateMeter
from rosutil import Processes, ros_node, spin_until

CLI = [sys.executable, "-m", "avalon_tools.cli"]
ROOT = Path(__file__).resolve().parents[2]


def avalon_types() -> list[type]:
    """Every message class of avalon_msgs, found from the .msg files (no hand-kept list)."""
    mod = importlib.import_module("avalon_msgs.msg")
    names = sorted(p.stem for p in (ROOT / "src" / "avalon_msgs" / "msg").glob("*.msg"))
    return [getattr(mod, n) for n in names]


def _value(base: str, seed: int):
    if base in ("double", "float"):
        return seed + 0.25
    if base == "boolean":
        return seed % 2 == 1
    if base in ("octet", "byte"):
        return bytes([seed % 256])
    if base.startswith("int") or base.startswith("uint") or base == "char":
        return seed % 100 + 1
    if base.startswith("string"):
        return f"s{seed}"
    raise AssertionError(base)


def fill(msg, seed: int = 1):
    """Give every field (recursively) a distinct non-default value."""
    from avalon_tools.core.echo import import_message_class

    for i, (name, t) in enumerate(type(msg).get_fields_and_field_types().items()):
        s = seed * 31 + i
        m = re.fullmatch(r"sequence<([^,>]+)(?:, \d+)?>", t) or re.fullmatch(r"(.+)\[(\d+)\]", t)
        if m:
            base = m.group(1)
            n = int(m.group(2)) if t.endswith("]") else 2
            if "/" in base:
                setattr(msg, name, [fill(import_message_class(base)(), s + k) for k in range(n)])
            else:
                setattr(msg, name, [_value(base, s + k) for k in range(n)])
        elif "/" in t:
            fill(getattr(msg, name), s)
        else:
            setattr(msg, name, _value(t, s))
    return msg


def _fields(msg) -> dict:
    """Expected mapping: every field name, recursively, with plain values."""
    out = {}
    for name in type(msg).get_fields_and_field_types():
        v = getattr(msg, name)
        if hasattr(type(v), "get_fields_and_field_types"):
            out[name] = _fields(v)
        elif isinstance(v, (list, tuple)) or hasattr(v, "tolist"):
            seq = v.tolist() if hasattr(v, "tolist") else list(v)
            out[name] = [_fields(x) if hasattr(type(x), "get_fields_and_field_types") else x for x in seq]
        else:
            out[name] = v
    return out


@pytest.mark.parametrize("cls", avalon_types(), ids=lambda c: c.__name__)
def test_yaml_prints_every_field_and_round_trips(cls) -> None:
    msg = fill(cls())
    text = message_to_yaml(msg)
    parsed = yaml.safe_load(text)
    assert parsed == _fields(msg), "every field, in order, with its value"
    assert list(parsed) == list(cls.get_fields_and_field_types())
    back = set_message_fields(cls(), parsed)  # YAML -> message, generically
    assert back == msg
    assert len(message_to_csv(msg).split(",")) == len(csv_header(msg))  # no commas in the filled strings


def test_nan_fields_and_field_paths() -> None:
    from avalon_msgs.msg import AvoidanceStatus, Contact

    msg = AvoidanceStatus(heading=math.nan, contacts=[Contact(mmsi=7, cpa=12.5)])
    assert "heading: .nan" in message_to_yaml(msg)
    assert get_field(msg, "contacts[0].cpa") == 12.5 and get_field(msg, "contacts.0.mmsi") == 7
    with pytest.raises(MessageFieldError, match="no field 'cpx'"):
        get_field(msg, "contacts.0.cpx")
    with pytest.raises(MessageFieldError, match="has 1 elements"):
        get_field(msg, "contacts.3")
    with pytest.raises(MessageFieldError, match="outside the uint32 range"):
        set_message_fields(AvoidanceStatus(), {"contacts": [{"mmsi": -1}]})
    with pytest.raises(MessageFieldError, match="has no field 'nope'"):
        set_message_fields(AvoidanceStatus(), {"nope": 1})


def test_rate_meter() -> None:
    m = RateMeter(window=100)
    assert m.stats() is None
    for i in range(50):
        m.add(i * 0.1)
    s = m.stats()
    assert s.rate_hz == pytest.approx(10.0) and s.std_s == pytest.approx(0.0, abs=1e-9) and s.window == 50
    assert s.format().startswith("average rate: 10.000")


# --- against a live graph -------------------------------------------------------------------------


def _cli(procs: Processes, tmp: Path, name: str, *args: str) -> tuple[subprocess.Popen, Path]:
    log = tmp / f"{name}.log"
    return procs.start([*CLI, *args], log=log), log


def test_echo_list_hz_pub_live(tmp_path: Path) -> None:
    from avalon_msgs.msg import AvoidanceStatus, HeadingCommand, Route, SimTruth

    procs = Processes()
    try:
        with ros_node("topic_test") as (node, ex):
            samples = {
                "e/avoid": fill(AvoidanceStatus()),
                "e/truth": fill(SimTruth()),
                "e/route": fill(Route()),
            }
            pubs = {
                "e/avoid": node.create_publisher(AvoidanceStatus, "e/avoid", COMMAND),
                "e/truth": node.create_publisher(SimTruth, "e/truth", SENSOR),
                "e/route": node.create_publisher(Route, "e/route", LATCHED),
            }
            got: list[HeadingCommand] = []
            node.create_subscription(HeadingCommand, "e/cmd", got.append, COMMAND)
            runs = {
                "avoid": _cli(procs, tmp_path, "avoid", "topic", "echo", "e/avoid", "--once"),
                "truth": _cli(procs, tmp_path, "truth", "topic", "echo", "/e/truth", "--once"),
                "route": _cli(procs, tmp_path, "route", "topic", "echo", "e/route", "--once"),
                "csv": _cli(
                    procs,
                    tmp_path,
                    "csv",
                    "topic",
                    "echo",
                    "e/avoid",
                    "--csv",
                    "--csv-header",
                    "--count",
                    "2",
                ),
                "field": _cli(
                    procs, tmp_path, "field", "topic", "echo", "e/truth", "--field", "force_sail", "--once"
                ),
                "hz": _cli(procs, tmp_path, "hz", "topic", "hz", "e/truth", "--duration", "3"),
                "list": _cli(
                    procs, tmp_path, "list", "topic", "list", "-t", "--spin-time", "8"
                ),  # discovery is slow on a loaded machine
                "pub": _cli(
                    procs,
                    tmp_path,
                    "pub",
                    "topic",
                    "pub",
                    "e/cmd",
                    "avalon_msgs/msg/HeadingCommand",
                    "{heading: 1.5, point_of_sail: 2, header: auto}",
                    "--times",
                    "3",
                    "-r",
                    "20",
                ),
            }
            pubs["e/route"].publish(samples["e/route"])

            def step() -> bool:
                for k in ("e/avoid", "e/truth"):
                    pubs[k].publish(samples[k])
                ex.spin_once(timeout_sec=0.05)  # ~20 Hz
                return all(p.poll() is not None for p, _ in runs.values())

            assert spin_until(ex, step, 90.0), {k: log.read_text() for k, (_, log) in runs.items()}
            spin_until(ex, lambda: len(got) >= 3, 5.0)
    finally:
        procs.close()
    out = {k: log.read_text() for k, (_, log) in runs.items()}
    for k, (p, _) in runs.items():
        assert p.returncode == 0, (k, out[k])
    for key, topic in (("avoid", "e/avoid"), ("truth", "e/truth"), ("route", "e/route")):
        doc = out[key].split("\n---\n")[0]
        assert yaml.safe_load(doc) == _fields(samples[topic]), f"echo of {topic} must print every field"
    lines = out["csv"].strip().splitlines()
    assert lines[0] == ",".join(csv_header(samples["e/avoid"])) and lines[1] == message_to_csv(
        samples["e/avoid"]
    )
    assert len(lines) == 3
    assert yaml.safe_load(out["field"].split("\n---\n")[0]) == list(samples["e/truth"].force_sail)
    rates = [float(x) for x in re.findall(r"average rate: ([\d.]+)", out["hz"])]
    assert rates and 5.0 < rates[-1] < 40.0  # ~20 Hz published; the shared machine adds jitter
    assert "/e/avoid [avalon_msgs/msg/AvoidanceStatus]" in out["list"]
    assert "/e/route [avalon_msgs/msg/Route]" in out["list"]
    assert (
        len(got) == 3 and got[0].heading == 1.5 and got[0].point_of_sail == 2 and got[0].header.stamp.sec > 0
    )


@pytest.mark.parametrize(
    "args, needle",
    [
        (("topic", "echo", "/no/such/topic", "--timeout", "1"), "topic '/no/such/topic' is not published"),
        (("topic", "echo", "/x", "avalon_msgs/msg/Nope", "--timeout", "1"), "has no message type 'Nope'"),
        (
            ("topic", "pub", "/x", "avalon_msgs/msg/HeadingCommand", "{headng: 1}", "--once"),
            "no field 'headng'",
        ),
        (("topic", "pub", "/x", "avalon_msgs/msg/HeadingCommand", "{heading: [1}", "--once"), "bad YAML"),
        (("topic", "pub", "/x", "no_pkg/msg/Foo", "{}"), "unknown message package 'no_pkg'"),
    ],
)
def test_one_line_errors(args: tuple[str, ...], needle: str) -> None:
    res = subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], res.stderr
