"""Errors a user can act on.

Every problem with user input (a landmark file, a config value, a video) is raised as a
:class:`ReproError` subclass whose message names the file or field and what was expected.
The command-line shell prints the message and exits with status 2 instead of a traceback.
"""
from __future__ import annotations

import errno
import os
from contextlib import contextmanager
from typing import Iterator

__all__ = ["ReproError", "DataError", "ConfigError", "ModelError", "OptionalDependencyError", "StorageError",
           "io_operation"]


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


class StorageError(ReproError, OSError):
    """A file or directory cannot be read or written (permissions, read-only or full disk, a
    path occupied by a file). The message names the path and the operation."""

    _REASONS = {
        errno.ENOSPC: "no space left on the device (disk full)",
        errno.EDQUOT: "disk quota exceeded",
        errno.EROFS: "read-only file system",
        errno.EACCES: "permission denied",
        errno.EPERM: "operation not permitted",
        errno.ENOTDIR: "a file is in the way (a directory was expected)",
        errno.EEXIST: "a file is in the way",
        errno.EISDIR: "a directory is in the way (a file was expected)",
    }

    @classmethod
    def from_os_error(cls, exc: OSError, *, operation: str, path: str | os.PathLike | None = None) -> "StorageError":
        """``<path>: cannot <operation>: <reason>`` for an :class:`OSError` raised by ``operation``."""
        where = exc.filename if exc.filename is not None else path
        reason = cls._REASONS.get(exc.errno, exc.strerror or str(exc))
        err = cls(f"{where}: cannot {operation}: {reason}" if where is not None else f"cannot {operation}: {reason}")
        err.errno = exc.errno
        return err


@contextmanager
def io_operation(operation: str, path: str | os.PathLike | None = None) -> Iterator[None]:
    """Turn an :class:`OSError` raised inside into a :class:`StorageError` naming the path (the
    failing file's, else ``path``) and ``operation`` (e.g. ``"create the run directory"``)."""
    try:
        yield
    except StorageError:
        raise
    except OSError as exc:
        raise StorageError.from_os_error(exc, operation=operation, path=path) from exc
