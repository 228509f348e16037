"""Exceptions of the avalon_control core."""

from __future__ import annotations


class ControlError(ValueError):
    """Bad controller input or configuration; the message names the problem in one line."""


class ControlConfigError(ControlError):
    """A controller parameter is unknown or out of its allowed range."""
