"""Where a run came from: code version, command line and machine, recorded at run time.

The report shows these; it cannot find them out later (the checkout may have moved on by the
time a report is built), so the run writes them into ``results.json`` under ``provenance``.
Nothing here fails a run: a missing ``git`` or a copy outside a checkout gives ``None`` with the
reason.
"""
from __future__ import annotations

import os
import platform
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from repro import __version__, paths

__all__ = ["git_state", "machine", "cpu_model", "run_provenance", "package_versions"]

_VERSIONED = ("numpy", "scipy", "scikit-learn", "pandas", "hydra-core", "omegaconf", "mlflow", "robosuite", "mujoco")
"""Libraries whose versions every run records."""

_versions: dict[str, str] = {}


def package_versions() -> dict[str, str]:
    """Versions of repro, Python and the libraries that decide or record a result."""
    # Memoised: reading nine packages' metadata costs ~13 ms, a fifth of a cached run, and
    # installed versions do not change while a process runs.
    if not _versions:
        _versions.update({"repro": __version__, "python": platform.python_version()})
        for name in _VERSIONED:
            try:
                _versions[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                _versions[name] = "not installed"
    return dict(_versions)


def _git(root: Path, *args: str) -> str:
    out = subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10, check=True
    )
    return out.stdout.rstrip("\n")  # not strip(): porcelain lines start with a status column


def git_state(root: Path | None = None) -> dict[str, Any]:
    """Commit, branch and dirty flag of the checkout holding the ``repro`` source.

    ``dirty`` (the one definition every record uses): tracked files differ from the commit.
    Untracked files are left out, so the outputs and scratch files of a checkout do not make
    every run dirty. ``dirty_files`` lists up to 20.
    """
    root = Path(root) if root else paths.source_checkout()
    status_args = ["status", "--porcelain", "--untracked-files=no"]
    try:
        commit = _git(root, "rev-parse", "HEAD").strip()
        branch = _git(root, "rev-parse", "--abbrev-ref", "HEAD").strip()
        status = _git(root, *status_args).splitlines()
    except (OSError, subprocess.SubprocessError) as exc:
        reason = getattr(exc, "stderr", None) or str(exc)
        return {"commit": None, "branch": None, "dirty": None, "dirty_files": [], "reason": reason.strip()}
    return {
        "commit": commit,
        "branch": branch,
        "dirty": bool(status),
        "dirty_files": [line[3:] for line in status[:20]],
        "reason": None,
    }


def _memory_bytes() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def cpu_model() -> str:
    """The CPU's model name (from /proc/cpuinfo where there is one)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict[str, Any]:
    """OS, CPU and memory of this machine (no host name: reports get shared)."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "memory_bytes": _memory_bytes(),
        "python": platform.python_version(),
    }


def run_provenance(command: str = "run", argv: list[str] | None = None) -> dict[str, Any]:
    """Git state, the command line and the machine.

    The command line is ``repro <command> <args>`` when the process is the ``repro`` command
    (``repro.app.cli`` renames ``sys.argv[0]`` to ``repro-<command>`` for Hydra); called from
    Python (a test, a notebook) it is ``None``, since ``sys.argv`` then belongs to another program.
    """
    if argv is None and Path(sys.argv[0]).name == f"repro-{command}":
        argv = sys.argv[1:]
    return {
        "git": git_state(),
        "command": shlex.join(["repro", command, *argv]) if argv is not None else None,
        "argv": list(argv) if argv is not None else None,
        "machine": machine(),
    }
