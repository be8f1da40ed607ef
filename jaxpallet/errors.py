"""Errors raised for bad input: each carries a one-line message naming the value."""

from __future__ import annotations


class JaxpalletError(ValueError):
    """Base class: bad input (a config value, a pose, a data file)."""

    def __init__(self, message: str):
        # One line, always: the CLI prints exactly this and exits non-zero.
        super().__init__(" ".join(str(message).split()))


class ConfigError(JaxpalletError):
    """A robot, task or run configuration value is missing or out of range."""


class UnreachablePoseError(JaxpalletError):
    """A pose lies outside the arm's workspace."""


class DataFileError(JaxpalletError):
    """A measured-data file is missing, malformed or too short."""
