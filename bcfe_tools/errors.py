"""The package's exceptions: one root, one subclass per kind of bad input or failure.

Every message says what was wrong (file, key, column, row, joint) and what was expected,
so the CLI can print it as one line and exit with code 2.
"""
from __future__ import annotations


class BcfeError(Exception):
    """Root of every error bcfe raises on purpose."""

    #: the CLI's exit code for this kind of error (2: bad input or usage)
    exit_code = 2


class ModelError(BcfeError):
    """A robot model file is missing, unparsable or unsupported."""


class ProfileError(BcfeError):
    """A plant profile is missing a key, has a bad value, or does not match the model."""


class LogError(BcfeError):
    """A recorded log (CSV/Parquet) is malformed: columns, values, timestamps, units."""


class FitError(BcfeError):
    """A friction fit failed (solver status, too little data); names joint and model."""


class ConfigError(BcfeError):
    """A controller config (bcfe.toml) has an unknown, missing or invalid key."""


class RunError(BcfeError):
    """A run folder or stage output that a command needs is missing or inconsistent."""


class SimulationError(BcfeError):
    """A simulation diverged (MuJoCo instability, latched controller fault, non-finite
    metric): its numbers are not results. The CLI exits with code 3."""

    exit_code = 3
