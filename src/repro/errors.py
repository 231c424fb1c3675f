"""Errors a user can act on.

Every problem with user input (a landmark file, a config value, a video) is raised as a
:class:`ReproError` subclass whose message names the file or field and what was expected.
The command-line shell prints the message and exits with status 2 instead of a traceback.
"""
from __future__ import annotations

__all__ = ["ReproError", "DataError", "ConfigError", "ModelError", "OptionalDependencyError"]


class ReproError(Exception):
    """Base class of errors caused by input the user can fix."""


class DataError(ReproError, ValueError):
    """A landmark table, feature array or video is malformed.

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    source : str, optional
        The file (or in-memory origin) the data came from; prefixed to the message.
    field : str, optional
        The column or field that is wrong.
    """

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.source = source
        self.field = field
        where = ": ".join(p for p in (source, f"column '{field}'" if field else None) if p)
        super().__init__(f"{where}: {message}" if where else message)


class ConfigError(ReproError, ValueError):
    """A configuration value is invalid in a way the schema cannot express."""


class ModelError(ReproError, ValueError):
    """The model cannot be fitted or applied to the data it was given."""


class OptionalDependencyError(ReproError, ImportError):
    """A feature needs a package that is not installed; the message names the install command."""
