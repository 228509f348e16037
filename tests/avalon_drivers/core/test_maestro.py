"""Pololu Maestro compact protocol, calibration and the emulator."""

from __future__ import annotations

import math

import pytest

from avalon_drivers.core.maestro import (
    ACTUATORS,
    CALIBRATION_PARAMS,
    DEFAULT_CALIBRATIONS,
    ERROR_SERIAL_PROTOCOL,
    MaestroEmulator,
    MaestroError,
    ServoCalibration,
    declare_calibration,
    decode_position,
    encode_get_errors,
    encode_get_position,
    encode_set_speed,
    encode_set_target,
    qus_to_us,
    us_to_qus,
)


def test_set_target_bytes_match_pololu_manual_example() -> None:
    # Manual: target 1500 us = 6000 qus on channel 2 -> 0x84, 0x02, 0x70, 0x2E.
    assert encode_set_target(2, 6000) == bytes([0x84, 0x02, 0x70, 0x2E])
    # Pololu protocol, device 12: 0xAA, 0x0C, 0x04, 0x02, 0x70, 0x2E.
    assert encode_set_target(2, 6000, device=12) == bytes([0xAA, 0x0C, 0x04, 0x02, 0x70, 0x2E])


def test_get_position_and_reply_decoding() -> None:
    assert encode_get_position(5) == bytes([0x90, 0x05])
    assert decode_position(bytes([0x70, 0x17])) == 0x1770 == 6000
    with pytest.raises(MaestroError, match="2 bytes"):
        decode_position(b"\x01")


@pytest.mark.parametrize("channel,value", [(-1, 6000), (24, 6000), (0, -1), (0, 16384)])
def test_out_of_range_arguments_raise(channel: int, value: int) -> None:
    with pytest.raises(MaestroError):
        encode_set_target(channel, value)


def test_all_14_bit_values_round_trip_through_the_bytes() -> None:
    for value in range(0, 16384, 7):
        cmd = encode_set_target(1, value)
        assert all(b < 0x80 for b in cmd[1:])
        assert cmd[2] | (cmd[3] << 7) == value


def test_calibration_linear_limits_and_reversed() -> None:
    cal = ServoCalibration(channel=0, center_us=1500, us_per_rad=800, min_us=1100, max_us=1900)
    assert cal.angle_to_us(0.0) == 1500
    assert cal.angle_to_us(0.25) == pytest.approx(1700)
    assert cal.us_to_angle(1700) == pytest.approx(0.25)
    assert cal.angle_to_us(1.0) == 1900 and cal.angle_to_us(-1.0) == 1100  # clamped
    assert cal.angle_to_us(math.nan) == 1500
    assert cal.angle_limits == pytest.approx((-0.5, 0.5))
    rev = ServoCalibration(channel=1, center_us=1450, us_per_rad=800, min_us=1000, max_us=2000, reversed=True)
    assert rev.angle_to_us(0.25) == pytest.approx(1250)
    assert rev.us_to_angle(1250) == pytest.approx(0.25)
    assert rev.qus_to_angle(rev.angle_to_qus(0.123)) == pytest.approx(0.123, abs=1 / (4 * 800))
    assert us_to_qus(1500.3) == 6001 and qus_to_us(6001) == 1500.25


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(channel=30), "channel"),
        (dict(channel=0, us_per_rad=0), "us_per_rad"),
        (dict(channel=0, min_us=2000, max_us=1000), "min_us"),
        (dict(channel=0, center_us=900), "center_us"),
    ],
)
def test_bad_calibration_raises(kwargs: dict, match: str) -> None:
    with pytest.raises(MaestroError, match=match):
        ServoCalibration(**kwargs)


def test_emulator_targets_positions_and_rate_limit() -> None:
    emu = MaestroEmulator(channels=3, rate_us_per_s=1000.0)
    assert emu.feed(encode_get_position(0)) == bytes([6000 & 0xFF, 6000 >> 8])
    assert emu.feed(encode_set_target(0, us_to_qus(1800))) == b""
    assert emu.target_us(0) == 1800
    emu.advance(0.1)  # 100 us at 1000 us/s
    assert emu.position_us(0) == pytest.approx(1600)
    assert decode_position(emu.feed(encode_get_position(0))) == us_to_qus(1600)
    emu.advance(1.0)
    assert emu.position_us(0) == 1800  # reached, no overshoot
    emu.feed(encode_set_target(0, us_to_qus(1000)))
    emu.advance(0.2)
    assert emu.position_us(0) == pytest.approx(1600)
    assert emu.position_us(1) == 1500  # other channels untouched


def test_emulator_speed_command_and_limits() -> None:
    emu = MaestroEmulator(channels=2, rate_us_per_s=1e6, min_us=1000, max_us=2000)
    emu.feed(encode_set_speed(1, 10))  # 10 * 0.25 us / 10 ms = 250 us/s
    emu.feed(encode_set_target(1, us_to_qus(1750)))
    emu.advance(0.5)
    assert emu.position_us(1) == pytest.approx(1625)
    emu.feed(encode_set_target(0, us_to_qus(2400)))
    assert emu.target_us(0) == 2000  # clamped to the channel limit
    emu.feed(encode_set_target(0, 0))
    assert emu.target_us(0) == 0  # pulses off; position kept
    emu.advance(1.0)
    assert emu.position_us(0) == 1500


def test_emulator_replies_across_split_and_batched_bytes() -> None:
    emu = MaestroEmulator(channels=4)
    batch = encode_set_target(3, 7000) + encode_get_position(3) + encode_get_position(0)
    reply = b"".join(emu.feed(batch[i : i + 1]) for i in range(len(batch)))
    assert reply == bytes([6000 & 0xFF, 6000 >> 8]) * 2  # positions not moved yet
    emu.advance(10.0)
    assert decode_position(emu.feed(encode_get_position(3))) == 7000


def test_emulator_pololu_protocol_and_other_devices() -> None:
    emu = MaestroEmulator(channels=2, device=12)
    emu.feed(encode_set_target(1, 5000, device=12))
    assert emu.target_us(1) == 1250
    emu.feed(encode_set_target(1, 7000, device=13))  # addressed to another device
    assert emu.target_us(1) == 1250
    assert emu.feed(encode_get_position(1, device=13)) == b""
    assert len(emu.feed(encode_get_position(1, device=12))) == 2
    assert decode_position(emu.feed(encode_get_errors())) == 0


def test_emulator_protocol_errors_flagged_not_raised() -> None:
    emu = MaestroEmulator(channels=2)
    emu.feed(bytes([0x84, 0x01]) + encode_set_target(0, 5000))  # interrupted command
    assert emu.target_us(0) == 1250 and emu.target_us(1) == 1500
    emu.feed(bytes([0x10, 0x20]))  # data bytes with no command
    emu.feed(bytes([0xFF]))  # unknown command
    emu.feed(encode_set_target(5, 6000))  # channel beyond this emulator
    errors = decode_position(emu.feed(encode_get_errors()))
    assert errors & ERROR_SERIAL_PROTOCOL
    assert decode_position(emu.feed(encode_get_errors())) == 0  # reading clears them
    emu.feed(bytes(range(256)) * 3)  # random bytes: no exception


def test_emulator_moving_state_and_go_home() -> None:
    emu = MaestroEmulator(channels=1, rate_us_per_s=100.0)
    emu.feed(encode_set_target(0, 8000))
    assert emu.feed(bytes([0x93])) == b"\x01"
    emu.advance(100.0)
    assert emu.feed(bytes([0x93])) == b"\x00"
    emu.feed(bytes([0xA2]))
    assert emu.target_us(0) == 1500


def test_declare_calibration_declares_every_field_with_defaults_and_ranges() -> None:
    declared: dict[str, tuple] = {}

    def declare(name: str, default, description: str, value_range):
        declared[name] = (default, description, value_range)
        return 3 if name == "sail.channel" else default

    cal = declare_calibration("sail", declare)
    assert list(declared) == [f"sail.{p.field}" for p in CALIBRATION_PARAMS]
    assert declared["sail.channel"] == (2, "sail: Maestro channel", (0, 23))
    assert declared["sail.reversed"][2] is None
    assert cal == ServoCalibration(channel=3, center_us=1500.0, us_per_rad=1000.0 / math.pi)
    assert set(ACTUATORS) == set(DEFAULT_CALIBRATIONS)


def test_declare_calibration_names_the_actuator_of_a_bad_value() -> None:
    def declare(name: str, default, description: str, value_range):
        return 2500.0 if name == "rudder_left.center_us" else default

    with pytest.raises(MaestroError, match="rudder_left: center_us 2500.0 outside"):
        declare_calibration("rudder_left", declare)
