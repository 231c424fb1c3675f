"""Import robosuite once, turning a missing or broken install into one clear error.

The installed versions are checked first (:func:`repro.robot.robosuite_setup.check_versions`), then
robosuite is imported. Any failure raises :class:`repro.errors.OptionalDependencyError` naming
the install command, which the command-line shell prints as one line (exit status 2).

Two known, harmless start-up warnings of robosuite are filtered by exact message prefix (not by
level), so every other robosuite message still reaches the console:

- "Could not import robosuite_models": optional extra robot models; the Kinova3 is built in.
- "Could not load the mink-based whole-body IK": only the GR1 humanoid's default IK uses it.

robosuite's "No private macro file" warning is not filtered: it is silenced the way robosuite
intends, by its ``macros_private.py`` (written by ``make venv``, see :mod:`repro.robot.robosuite_setup`).
"""
from __future__ import annotations

import logging
import os
import sys

from repro.robot.robosuite_setup import INSTALL_HINT, check_versions

__all__ = ["INSTALL_HINT", "require_robosuite"]

_HARMLESS_PREFIXES = (
    "Could not import robosuite_models",
    "Could not load the mink-based whole-body IK",
)


class _KnownNoiseFilter(logging.Filter):
    """Drop exactly robosuite's two known-harmless start-up warnings (see module docstring)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith(_HARMLESS_PREFIXES)


def require_robosuite():
    """Import and return the ``robosuite`` module, or raise a clear error.

    Cheap after the first call (the module is cached in ``sys.modules``), so every entry point
    of :mod:`repro.robot` calls it.

    Returns
    -------
    module
        The imported ``robosuite`` package.

    Raises
    ------
    repro.errors.OptionalDependencyError
        robosuite or mujoco is missing, has an unsupported version, or fails to import; the
        message names the install command.
    """
    from repro.errors import OptionalDependencyError

    module = sys.modules.get("robosuite")
    if module is not None:
        return module
    # sys.modules["robosuite"] = None (how tests simulate a missing package) skips the metadata
    # check and makes the import below raise ImportError.
    if "robosuite" not in sys.modules:
        check_versions()
    logger = logging.getLogger("robosuite_logs")  # the name robosuite's DefaultLogger uses
    if not any(isinstance(f, _KnownNoiseFilter) for f in logger.filters):
        logger.addFilter(_KnownNoiseFilter())
    try:
        import robosuite
    except ImportError as exc:
        raise OptionalDependencyError(
            f"the robot stage needs robosuite, which cannot be imported ({exc}); {INSTALL_HINT}"
        ) from None
    except Exception as exc:  # a broken install fails in many ways (AttributeError, OSError, ...)
        gl = os.environ.get("MUJOCO_GL")
        # robosuite sets up OpenGL at import: a GL backend whose library is missing (e.g.
        # MUJOCO_GL=osmesa without libOSMesa) fails here, and reinstalling would not help.
        hint = (
            f"MUJOCO_GL={gl} is set and its OpenGL library may be missing: unset it or use "
            "MUJOCO_GL=egl (see docs/robot.md); otherwise "
            if gl else ""
        )
        raise OptionalDependencyError(
            f"robosuite failed to import ({type(exc).__name__}: {exc}); {hint}{INSTALL_HINT}"
        ) from None
    return robosuite
