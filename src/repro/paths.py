"""Where the project's directories are: the one place that knows.

The project root is the parent of ``conf/``; ``REPRO_CONF_DIR`` moves ``conf/`` (and with it
the root, where the MLflow store and the stage cache live by default). ``REPRO_CACHE_DIR`` and
``MLFLOW_TRACKING_URI`` move the cache and the store on their own. The source checkout (whose
git state a run records) is where this package's code is, wherever ``conf/`` is.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["package_dir", "source_checkout", "conf_dir", "project_root", "cache_dir", "tracking_uri", "in_project",
           "OUTPUTS_DIR", "MULTIRUN_DIR", "REPORTS_SUBDIR", "run_roots"]

_PACKAGE = Path(__file__).resolve().parent

OUTPUTS_DIR = "outputs"
"""Where Hydra puts single runs, relative to the working directory (``hydra.run.dir`` of
``conf/hydra/default.yaml``, which a test holds to this name); git-ignored."""
MULTIRUN_DIR = "multirun"
"""Where Hydra puts sweeps, relative to the working directory (``hydra.sweep.dir``)."""
REPORTS_SUBDIR = "reports"
"""``repro report``'s default output, ``<outputs>/reports/<name>``."""


def package_dir() -> Path:
    """The installed `repro` package (`src/repro/`): every module this project runs."""
    return _PACKAGE


def source_checkout() -> Path:
    """The checkout holding the ``repro`` source (``src/repro/`` -> its grandparent)."""
    return _PACKAGE.parents[1]


def conf_dir() -> Path:
    """``$REPRO_CONF_DIR``, else the checkout's ``conf/``."""
    env = os.environ.get("REPRO_CONF_DIR")
    return Path(env).resolve() if env else source_checkout() / "conf"


def project_root() -> Path:
    """The project directory: the parent of :func:`conf_dir`."""
    return conf_dir().parent


def cache_dir() -> Path:
    """The stage cache: ``$REPRO_CACHE_DIR``, else ``<project>/.cache/repro``."""
    env = os.environ.get("REPRO_CACHE_DIR")
    return Path(env) if env else project_root() / ".cache" / "repro"


def tracking_uri() -> str:
    """The MLflow store: ``$MLFLOW_TRACKING_URI``, else ``sqlite:///<project>/mlruns.db``."""
    return os.environ.get("MLFLOW_TRACKING_URI") or f"sqlite:///{project_root() / 'mlruns.db'}"


def in_project(path: str | os.PathLike) -> Path:
    """``path`` with ``~`` expanded; a relative path is taken against the project root."""
    p = Path(path).expanduser()
    return p if p.is_absolute() else project_root() / p


def run_roots(cwd: str | os.PathLike | None = None) -> list[Path]:
    """The directories runs and sweeps land in by default: ``outputs/`` and ``multirun/`` of
    the working directory (Hydra's run and sweep directories are relative to it)."""
    base = Path(cwd) if cwd is not None else Path.cwd()
    return [base / OUTPUTS_DIR, base / MULTIRUN_DIR]
