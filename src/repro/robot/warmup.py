"""``python -m repro.robot.warmup``: compile robosuite's numba kernels once, at ``make venv`` time.

robosuite 1.5.1 compiles its controller kernels (``robosuite.utils.control_utils``,
``transform_utils``) with numba on first use and caches them on disk (``CACHE_NUMBA = True``,
in the package's ``__pycache__``). One warmed-up environment compiles them for all four tasks
(docs/robot.md), so building the wave environment here moves that one-off cost from the first
``make reproduce`` (or ``repro robot``) into ``make venv``.
"""
from __future__ import annotations

import sys
import time

from repro.config import RobotConfig
from repro.robot.tasks import TaskEnvs

__all__ = ["warm_up", "main"]


def warm_up() -> float:
    """Build and warm up one task environment (compiling or loading the kernels); seconds taken."""
    start = time.perf_counter()
    with TaskEnvs(RobotConfig()) as envs:
        envs.get("wave")
    return time.perf_counter() - start


def main() -> int:
    seconds = warm_up()
    print(f"robosuite numba kernels compiled or loaded from the cache in {seconds:.1f} s")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
