"""Errors of the avalon tools."""


class CliError(Exception):
    """A user mistake: printed as one line, exit code 2, no traceback."""
