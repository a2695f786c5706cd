"""Exceptions of the bag tools; every message names the file and what is wrong with it."""

from __future__ import annotations

from pulltoy_ros.core.errors import PulltoyError


class BagError(PulltoyError):
    """A bag file is unreadable, truncated, foreign, or would be written over."""


class SchemaError(BagError):
    """A message type's ``.msg`` definition or type hash cannot be found."""
