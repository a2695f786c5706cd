"""Exceptions of the core; each message names the value or file that was wrong."""

from __future__ import annotations

import enum
from typing import TypeVar


class PulltoyError(Exception):
    """Base class of every error raised by pulltoy_ros."""


class ConfigError(PulltoyError, ValueError):
    """A parameter, name or command value is invalid."""


class QTableError(PulltoyError):
    """A Q-table file is unreadable, corrupt or does not match the configuration."""


Choice = TypeVar('Choice', bound=enum.Enum)


def parse_choice(kind: type[Choice], name: str, what: str) -> Choice:
    """Return the member of ``kind`` whose value is ``name``, or raise listing the choices."""
    try:
        return kind(name)
    except ValueError:
        choices = ', '.join(member.value for member in kind)
        raise ConfigError(f'unknown {what} {name!r}; choose one of {choices}') from None
