"""Errors of the bag modules."""

from __future__ import annotations


class BagError(Exception):
    """A bag problem the user can act on; the message is one line naming the bag and the problem."""
