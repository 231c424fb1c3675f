"""Where a rerun of a sweep finds its earlier self, and whether anything is left to do.

:func:`resume_dir` names the sweep directory after the command (or ``sweep.name``) so that the
same command resumes in place. Whether anything is left to do:

* :func:`finished_sweep` -- the sweep ended complete last time (``sweep.json`` ``complete``,
  written by :func:`completion`) and nothing its jobs were composed or keyed from has changed
  since (:func:`fingerprint`: the command, every file of the config search path, the code
  version), nor any file a job wrote or read (sizes and modification times): then no job
  config is composed, no job launched and MLflow is not opened; otherwise every job is
  launched and finds its own earlier result (the resume index of :mod:`repro.app.jobs`);
* :func:`finished_jobs` -- per job, whether its run key has a registered result (keys derived
  by :class:`~repro.app.sweep_compose.JobConfigs`, milliseconds a job), for a launcher that
  submits only what is left (:mod:`repro.app.launcher`).
"""
from __future__ import annotations

import logging
import os
import re
from pathlib import Path
from typing import Any, Sequence

from omegaconf import OmegaConf, open_dict, read_write

from repro import paths
from repro.store.cache import StageCache, code_version, digest, file_sha256
from repro.run.experiment import run_key
from repro.run.manifest import JOB_FILE
from repro.app.job_record import read_json
from repro.app.job_resume import untouched
from repro.app.mlflow_store import resolve_uri
from repro.app.sweep_compose import JobConfigs, expand_sweep

__all__ = ["FINISHED_SWEEPER", "completion", "finished_jobs", "fingerprint", "finished_sweep", "planned_jobs",
           "resume_dir", "sweep_key", "use_dir"]

log = logging.getLogger("repro.app.sweep")


def planned_jobs(config) -> list[list[str]] | None:
    """The job override lists the basic sweeper (Hydra's, or
    :class:`~repro.app.sweep_compose.ComposeOnceSweeper`) will launch, in job-number order (None
    for other sweepers, whose jobs are not known in advance)."""
    if not str(OmegaConf.select(config, "hydra.sweeper._target_") or "").endswith(_BASIC_SWEEPERS):
        return None
    try:
        params = OmegaConf.select(config, "hydra.sweeper.params")
        return expand_sweep(list(config.hydra.overrides.task),
                            OmegaConf.to_container(params) if params is not None else None)
    except Exception as exc:  # only used to name jobs that never started
        log.debug("could not expand the sweep: %s", exc)
        return None


# Sweepers whose jobs are the product of the overrides (:func:`~repro.app.sweep_compose.expand_sweep`).
_BASIC_SWEEPERS = ("BasicSweeper", "ComposeOnceSweeper")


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


def finished_jobs(config, overrides_list: Sequence[Sequence[str]], *, config_loader: Any = None) -> list[bool]:
    """Per job (its overrides, in ``overrides_list``): whether it resumes (``sweep.resume``) and
    its run key already has a registered result in the resume index -- the lookup the job itself
    makes first. The keys come from :class:`~repro.app.sweep_compose.JobConfigs` (one composition
    per distinct set of group choices), equal to the keys the jobs compute."""
    configs = JobConfigs(config, config_loader)
    stores: dict[str, StageCache] = {}
    done = []
    for overrides in overrides_list:
        settings = configs.settings(list(overrides))
        if not settings.sweep.resume:
            done.append(False)
            continue
        store = stores.get(settings.cache.dir)
        if store is None:
            store = stores[settings.cache.dir] = StageCache(settings.cache.dir, enabled=True, verify=True)
        done.append(store.load("run", run_key(settings)) is not None)
    return done


# A sweeper that launches nothing (src/hydra_plugins/repro_launcher): a sweep found complete.
FINISHED_SWEEPER = "hydra_plugins.repro_launcher.FinishedSweeper"

# Environment variables the configs read (conf/*.yaml ``oc.env``): part of the fingerprint.
_ENV = ("MLFLOW_TRACKING_URI", "REPRO_CACHE_DIR")


def fingerprint(config) -> str:
    """Digest of what a sweep's job configs and run keys are made from, besides the resume
    index: the command (:func:`sweep_key`), the content of every file of Hydra's config search
    path, the package's code version, the project root and the environment the configs read.
    Equal fingerprints compose equal job configs."""
    sources: list[Any] = []
    for src in OmegaConf.select(config, "hydra.runtime.config_sources", default=None) or []:
        root = Path(str(src.path))
        if src.schema == "file" and root.is_dir():
            files = sorted(p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
            sources.append([str(root), [[str(f.relative_to(root)), file_sha256(f)] for f in files]])
        else:  # packaged configs (hydra's own, structured schemas): versioned with the code
            sources.append([str(src.schema), str(src.path)])
    from hydra import __version__ as hydra_version

    env = {k: os.environ.get(k) for k in _ENV}
    return digest("sweep-complete", sweep_key(config), sources, code_version(), hydra_version,
                  str(paths.project_root()), env)[:32]


def completion(state: dict[str, Any], rows: list[dict]) -> dict[str, Any] | None:
    """``sweep.json``'s ``complete`` record of a sweep whose every planned job succeeded (and,
    with tracking, whose parent run ended FINISHED): the fingerprint and each job's run key,
    MLflow run and input files -- what :func:`finished_sweep` checks on a rerun. None otherwise."""
    planned = state.get("planned")
    if not planned or not state.get("fingerprint") or len(rows) != len(planned):
        return None
    jobs = []
    for num, row in enumerate(rows):
        if row.get("job_num") != num or row.get("status") not in ("ok", "skipped") or not row.get("run_key"):
            return None
        if state.get("tracking_uri") and (row.get("mlflow_tracking_uri") != state["tracking_uri"]
                                          or not row.get("mlflow_run_id")):
            return None
        jobs.append({"run_key": row["run_key"], "mlflow_run_id": row.get("mlflow_run_id")})
    return {"fingerprint": state["fingerprint"], "tracking_uri": state.get("tracking_uri"), "jobs": jobs,
            "cache_dir": state.get("cache_dir")}


def finished_sweep(config, previous: dict[str, Any], planned: list[list[str]] | None, sweep_dir: Path, *,
                   fingerprint_now: str) -> bool:
    """Whether the sweep in ``sweep_dir`` (its ``sweep.json``: ``previous``) ended complete and
    nothing it was made from has changed since, so that rerunning it has nothing to do
    (``fingerprint_now``: :func:`fingerprint` of this command).

    Checked without composing a job config or opening MLflow: the :func:`fingerprint`; the
    tracking URI (a run tracked nowhere, or elsewhere, must be logged); per job its
    ``job.json`` (same sweep, run key, success), its resume-index entry (pointing at this job
    directory, its files untouched) and the data file it read. Any doubt answers False.
    """
    done = previous.get("complete")
    if not done or not planned or len(done.get("jobs", [])) != len(planned):
        return False
    if done.get("fingerprint") != fingerprint_now:
        return False
    tracking = OmegaConf.select(config, "tracking", default=None)
    uri = resolve_uri(tracking.uri) if tracking is not None and tracking.enabled else None
    if uri is not None and done.get("tracking_uri") != uri:
        return False
    if done.get("cache_dir") != str(config.cache.dir):
        return False
    store = StageCache(str(config.cache.dir), enabled=True, verify=False)
    for num, job in enumerate(done["jobs"]):
        job_dir = (sweep_dir / str(num)).resolve()
        record = read_json(job_dir / JOB_FILE) or {}
        if (record.get("status") not in ("ok", "skipped") or record.get("run_key") != job["run_key"]
                or record.get("sweep_id") != previous.get("sweep_id") or "inputs" not in record):
            return False
        entry = store.load("run", job["run_key"])
        if entry is None or Path(entry.data.get("run_dir", "")) != job_dir or not untouched(entry, job_dir):
            return False
        if uri is not None and (entry.data.get("mlflow") or {}).get("run_id") != job["mlflow_run_id"]:
            return False
        for path, stat in (record.get("inputs") or {}).items():
            try:
                st = os.stat(path)
            except OSError:
                return False
            if [st.st_size, st.st_mtime_ns] != stat:
                return False
    return True

