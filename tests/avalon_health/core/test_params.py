"""The health monitor's parameter table and the config it builds."""

from __future__ import annotations

import pytest

from avalon_health.core.common import HealthError
from avalon_health.core.monitor import SENSORS, MonitorConfig
from avalon_health.core.params import PARAM_SPECS, monitor_config

DEFAULTS = {s.name: s.default for s in PARAM_SPECS}
# read by the node for the yaw predictor, not part of MonitorConfig
PREDICTOR = {"use_model", "boat_params", "stability_sway"}


def test_names_are_unique_and_ranges_hold_the_defaults() -> None:
    assert len(DEFAULTS) == len(PARAM_SPECS)
    for s in PARAM_SPECS:
        if s.value_range is not None:
            assert not isinstance(s.default, (bool, str))
            assert s.value_range[0] <= s.default <= s.value_range[1], s.name


def test_defaults_are_the_cores() -> None:
    # the table names the configuration classes' defaults: they build the default config
    assert monitor_config(DEFAULTS, SENSORS) == MonitorConfig()


@pytest.mark.parametrize("spec", [s for s in PARAM_SPECS if s.name not in PREDICTOR], ids=lambda s: s.name)
def test_every_parameter_reaches_the_config(spec) -> None:
    base = monitor_config(DEFAULTS, SENSORS)
    if isinstance(spec.default, bool):
        value: object = not spec.default
    elif isinstance(spec.default, str):
        value = "mean_abs" if spec.default != "mean_abs" else "bias"
    else:
        lo, hi = spec.value_range
        value = type(spec.default)(hi if spec.default != hi else lo)
    try:
        changed = monitor_config({**DEFAULTS, spec.name: value}, SENSORS)
    except HealthError:
        return  # the value was read and checked against the others
    assert changed != base


def test_lists_and_errors() -> None:
    cfg = monitor_config(DEFAULTS, ["gps"], ["sailor"], ["sailor"])
    assert cfg.sensors == ("gps",) and cfg.expected_nodes == ("sailor",)
    assert cfg.failsafe.critical_nodes == ("sailor",)
    with pytest.raises(HealthError):
        monitor_config({**DEFAULTS, "stability_statistic": "median"}, SENSORS)
