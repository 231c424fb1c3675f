"""Set-up steps for robosuite that must not import it: version check, private macro file.

Both run before ``import robosuite`` (:func:`repro.robot._deps.require_robosuite` calls
:func:`check_versions`; ``make venv`` runs ``python -m repro.robot.robosuite_setup``), so this module
lives outside :mod:`repro.robot`, whose import loads robosuite.

**Version check.** robosuite 1.5.1 needs ``mujoco<3.8`` (newer MuJoCo releases break its grasp
physics and controllers; see docs/robot.md). The installed versions are read from package
metadata.

**Private macro file.** robosuite 1.5.1 ends ``robosuite/macros.py`` with ``from robosuite.macros_private import *``
and logs "No private macro file found!" (three warning lines on every import) when that module
is missing. Its ``setup_macros.py`` script creates it by copying ``macros.py`` but asks on the
terminal before overwriting, so it cannot run unattended. This module does the same copy
non-interactively and never overwrites an existing file (it may hold a user's settings).

One setting differs from robosuite's defaults: ``CONSOLE_LOGGING_LEVEL = "WARNING"`` instead
of ``"INFO"``, which drops robosuite's per-environment "Loading controller configuration from
..." lines but keeps its warnings and errors.

The file is located with ``importlib.util.find_spec`` without importing robosuite (importing
it would print the very warning the file prevents).
"""
from __future__ import annotations

import importlib.util
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["INSTALL_HINT", "check_versions", "private_macros_path", "write_private_macros", "main"]

INSTALL_HINT = (
    'install it with `pip install "robosuite==1.5.1" "mujoco>=3.3,<3.8"` '
    "(or `make venv`, which installs the pinned requirements.lock)"
)
ROBOSUITE_VERSION = "1.5.1"
MUJOCO_BELOW = (3, 8)


def _version_tuple(text: str) -> tuple[int, ...]:
    parts = []
    for piece in text.split(".")[:3]:
        digits = "".join(ch for ch in piece if ch.isdigit())
        parts.append(int(digits) if digits else 0)
    return tuple(parts)


def check_versions() -> None:
    """Raise unless robosuite 1.5.1 and mujoco < 3.8 are installed (metadata only, no import).

    Raises
    ------
    repro.errors.OptionalDependencyError
        A package is missing or has an unsupported version; the message names the install command.
    """
    from repro.errors import OptionalDependencyError

    found = {}
    for name in ("robosuite", "mujoco"):
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            raise OptionalDependencyError(
                f"the robot stage needs {name}, which is not installed; {INSTALL_HINT}"
            ) from None
    if found["robosuite"] != ROBOSUITE_VERSION:
        raise OptionalDependencyError(
            f"the robot stage is validated with robosuite {ROBOSUITE_VERSION}, found "
            f"{found['robosuite']}; {INSTALL_HINT}"
        )
    if _version_tuple(found["mujoco"]) >= MUJOCO_BELOW:
        raise OptionalDependencyError(
            f"robosuite {ROBOSUITE_VERSION} does not work with mujoco {found['mujoco']} "
            f"(needs < 3.8); {INSTALL_HINT}"
        )

_HEADER = (
    "# robosuite private macros, written by `python -m repro.robot.robosuite_setup` (make venv):\n"
    "# a copy of robosuite/macros.py, as robosuite/scripts/setup_macros.py makes, with\n"
    "# CONSOLE_LOGGING_LEVEL lowered from INFO to WARNING. Edit freely; it is never overwritten.\n"
)


def private_macros_path() -> Path:
    """Where robosuite looks for ``macros_private.py`` (inside the installed package).

    Raises
    ------
    repro.errors.OptionalDependencyError
        robosuite is not installed.
    """
    spec = importlib.util.find_spec("robosuite")
    if spec is None or not spec.submodule_search_locations:
        from repro.errors import OptionalDependencyError

        raise OptionalDependencyError(f"robosuite is not installed; {INSTALL_HINT}")
    return Path(list(spec.submodule_search_locations)[0]) / "macros_private.py"


def write_private_macros() -> tuple[Path, bool]:
    """Create robosuite's ``macros_private.py`` unless it exists.

    Returns
    -------
    path : Path
        The private macro file.
    written : bool
        True if this call created it, False if it already existed (left untouched).
    """
    target = private_macros_path()
    if target.exists():
        return target, False
    source = target.with_name("macros.py").read_text()
    default_level = 'CONSOLE_LOGGING_LEVEL = "INFO"'
    if default_level not in source:
        raise RuntimeError(f"{target.with_name('macros.py')} has no line {default_level!r}; robosuite changed")
    text = _HEADER + source.replace(default_level, 'CONSOLE_LOGGING_LEVEL = "WARNING"', 1)
    tmp = target.with_name(".macros_private.py.tmp")
    tmp.write_text(text)
    tmp.replace(target)  # atomic: a half-written file would break every robosuite import
    return target, True


def main() -> int:
    from repro.errors import ReproError

    try:
        path, written = write_private_macros()
    except ReproError as exc:
        print(f"repro.robot.robosuite_setup: {exc}", file=sys.stderr)
        return 2
    print(f"{'wrote' if written else 'kept existing'} robosuite private macros: {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
