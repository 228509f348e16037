"""diagnostic_updater names and the one-publisher-per-input check (pure)."""

from avalon_common.core.diagnostics import (
    OK,
    WARN,
    DuplicateInput,
    duplicate_inputs,
    format_value,
    inputs_status,
    many_publishers_expected,
    status_name,
)


def test_status_names_follow_diagnostic_updater() -> None:
    assert status_name("gps_driver", "serial") == "gps_driver: serial"
    # a fully qualified name loses its namespace, as node.get_name() has none
    assert status_name("/boat/health_monitor", "gps") == "health_monitor: gps"


def test_values_as_text() -> None:
    assert format_value(0.1 + 0.2) == "0.3"
    assert format_value(3) == "3" and format_value(True) == "True" and format_value("a") == "a"


def test_two_endpoints_are_two_sources_even_with_one_name() -> None:
    dups = duplicate_inputs(
        {"/imu/data": ["/simulator", "/fake_imu"], "/gps/fix": ["/simulator"], "/clock": ["/simulator"] * 2}
    )
    assert dups == [
        DuplicateInput("/clock", ("/simulator", "/simulator")),
        DuplicateInput("/imu/data", ("/fake_imu", "/simulator")),
    ]
    level, message = inputs_status(dups, 3)
    assert level == WARN
    assert message == (
        "/clock from 2 publishers: /simulator, /simulator; /imu/data from 2 publishers: /fake_imu, /simulator"
    )
    assert inputs_status([], 3) == (OK, "one publisher or none on each of 3 inputs")


def test_many_publisher_topics_in_a_namespace() -> None:
    assert many_publishers_expected("/boat/heartbeat", "/boat")
    assert not many_publishers_expected("/heartbeat", "/boat")
    assert many_publishers_expected("/parameter_events", "/boat")
    assert many_publishers_expected("/mission/route", "/", extra=["mission/route"])
    assert not many_publishers_expected("/imu/data", "/")
