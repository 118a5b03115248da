"""The package's one error type for refused input, below every layer (files, config
and everything above raise it)."""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value or file that cannot be used; the message names the key."""
