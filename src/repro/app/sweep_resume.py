"""Where a rerun of a sweep finds its earlier self, and whether anything is left to do.

:func:`resume_dir` names the sweep directory after the command (or ``sweep.name``) so that the
same command resumes in place; :func:`nothing_left` tells, before any worker starts, whether
every planned job already has its results and its FINISHED MLflow run -- by the same run key
and resume index as :mod:`repro.app.jobs` -- so the sweep can check them in its own process.
"""
from __future__ import annotations

import logging
import re
from pathlib import Path

from omegaconf import OmegaConf, open_dict, read_write

from repro.cache import StageCache, digest
from repro.experiment import run_key
from repro.app.mlflow_store import resolve_uri

__all__ = ["IN_PROCESS_LAUNCHER", "nothing_left", "planned_jobs", "resume_dir", "sweep_key", "use_dir"]

log = logging.getLogger("repro.app.sweep")


def planned_jobs(config) -> list[list[str]] | None:
    """The job override lists Hydra's basic sweeper will launch, in job-number order (None for
    other sweepers, whose jobs are not known in advance)."""
    if not str(OmegaConf.select(config, "hydra.sweeper._target_") or "").endswith("BasicSweeper"):
        return None
    try:
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
        from hydra.core.override_parser.overrides_parser import OverridesParser

        params = OmegaConf.select(config, "hydra.sweeper.params")
        args = [f"{k}={v}" for k, v in (OmegaConf.to_container(params).items() if params is not None else [])]
        args += list(config.hydra.overrides.task)
        batches = BasicSweeper.split_arguments(OverridesParser.create().parse_overrides(args), None)
        return [list(job) for batch in batches for job in batch]
    except Exception as exc:  # only used to name jobs that never started
        log.debug("could not expand the sweep: %s", exc)
        return None


def sweep_key(config) -> str:
    params = OmegaConf.select(config, "hydra.sweeper.params")
    sweeper_params = OmegaConf.to_container(params, resolve=True) if params is not None else {}
    return digest("sweep", config.hydra.job.config_name, sorted(config.hydra.overrides.task), sweeper_params)[:16]


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("._") or "sweep"


def resume_dir(config) -> Path | None:
    """The sweep directory a rerun of the same command finds again, or None to keep Hydra's.

    A configured ``hydra.sweep.dir`` holding a timestamp (``${now:...}``, conf/hydra/default.yaml)
    can never be found again, so its fixed leading part (``multirun/``) is kept and the rest
    becomes ``<sweep.name>``, else ``<experiment>-<sweep key>`` (the digest of the command's
    overrides and sweeper params). A ``hydra.sweep.dir`` without a timestamp, or given on the
    command line, is already stable and is used as it is.
    """
    if any(str(o).lstrip("+").startswith("hydra.sweep.dir=") for o in config.hydra.overrides.hydra):
        return None
    raw = str(OmegaConf.to_container(config.hydra.sweep, resolve=False).get("dir", ""))
    if "${now:" not in raw:
        return None
    name = OmegaConf.select(config, "sweep.name", default=None)
    if not name:
        name = f"{OmegaConf.select(config, 'experiment', default=None) or 'sweep'}-{sweep_key(config)[:12]}"
    fixed = raw.split("${", 1)[0]
    root = Path(fixed) if fixed.endswith("/") else Path(fixed).parent
    return (root / _safe_name(str(name))).resolve()


def use_dir(config, sweep_dir: Path) -> None:
    """Make the launcher and every job (whose config Hydra recomposes from
    ``hydra.overrides.hydra`` plus the job's overrides) use ``sweep_dir``."""
    with read_write(config), open_dict(config):
        config.hydra.sweep.dir = str(sweep_dir)
        # quoted: a path with a comma or a space would otherwise parse as a sweep or break
        config.hydra.overrides.hydra.append("hydra.sweep.dir='{}'".format(str(sweep_dir).replace("'", "\\'")))


# Hydra's basic launcher (Hydra accepts only its own or hydra_plugins launchers): a resumed
# sweep with nothing left to compute runs its skipped jobs in the sweep's own process instead
# of starting workers, whose imports alone cost seconds each. Set by code, never composed.
IN_PROCESS_LAUNCHER = "hydra._internal.core_plugins.basic_launcher.BasicLauncher"


def nothing_left(config, planned: list[list[str]] | None, sweep_dir: Path) -> bool:
    """Whether every planned job already has complete results under its run key in this sweep
    directory, and (with tracking) a FINISHED MLflow run in this store -- by the same run key
    and registry as :mod:`repro.app.jobs` resumes from; any doubt answers False."""
    if not planned or not OmegaConf.select(config, "sweep.resume", default=False):
        return False
    from hydra import compose

    tracking = OmegaConf.select(config, "tracking", default=None)
    uri = resolve_uri(tracking.uri) if tracking is not None and tracking.enabled else None
    store = StageCache(str(config.cache.dir), enabled=True, verify=False)
    for num, overrides in enumerate(planned):
        settings = OmegaConf.to_object(compose(config_name=config.hydra.job.config_name, overrides=overrides))
        entry = store.load("run", run_key(settings))
        if entry is None or Path(entry.data.get("run_dir", "")) != (sweep_dir / str(num)).resolve():
            return False
        if uri is not None and (entry.data.get("mlflow") or {}).get("tracking_uri") != uri:
            return False
    return True


