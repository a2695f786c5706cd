"""Exceptions of the core; each message names the value or file that was wrong."""

from __future__ import annotations


class PulltoyError(Exception):
    """Base class of every error raised by pulltoy_ros."""


class ConfigError(PulltoyError, ValueError):
    """A parameter, name or command value is invalid."""


class QTableError(PulltoyError):
    """A Q-table file is unreadable, corrupt or does not match the configuration."""
