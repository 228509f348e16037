"""In-process ROS tests of avalon_common: each test gets its own rclpy context."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import rclpy


@pytest.fixture
def ros() -> Iterator[rclpy.Context]:
    """A fresh rclpy context (the session's private domain), shut down after the test."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)
