"""The Hydra callback of ``repro run -m``: parent MLflow run, summary.csv and aggregate.csv.

Jobs run in :mod:`repro.app.jobs`.

Sweep side (:class:`SweepCallback`, in ``conf/run.yaml``'s ``hydra.callbacks``):
``on_multirun_start`` reaps runs of killed processes, opens the parent MLflow run and writes
``sweep.json`` (parent run id, sweep id) into the sweep directory, where every job -- in any
launcher's process or on any SLURM node sharing the file system -- reads it.
``on_multirun_end`` reads every job's ``job.json`` and writes ``summary.csv`` (one row per
job) and ``aggregate.csv`` (one row per group of overrides except replicates -- ``sweep.replicate_keys``,
seeds by default -- with n, mean, std
and 95 % t-interval of every metric; ``aggregate_long.csv`` has the same numbers one row per
group and metric), logs them to the parent run and ends it.
"""
from __future__ import annotations

import logging
import math
import re
import time
import uuid
from pathlib import Path
from typing import Any, Iterable

import pandas as pd
import yaml
from hydra.experimental.callback import Callback
from omegaconf import OmegaConf, open_dict, read_write

from repro.atomic import atomic_path
from repro.cache import StageCache, digest
from repro.config import register_resolvers
from repro.experiment import run_key
from repro.app.jobs import read_json, write_json
from repro.manifest import JOB_FILE, SWEEP_FILE
from repro.stats import DEFAULT_REPLICATE_KEYS, is_replicate_key, mean_interval, metric_bounds, parse_override
from repro.app.tracking import RunTracker, experiment_id, get_client, reap_stale_runs, resolve_uri, run_label, run_tags

# A launcher's worker process unpickles this module's callback before it resolves the job's
# config, so registering here makes ${repro_root:} and ${repro_pid:} resolvable there.
register_resolvers()

__all__ = [
    "SUMMARY_FILE", "AGGREGATE_FILE", "AGGREGATE_LONG_FILE", "SweepCallback", "collect_jobs", "write_summary",
    "aggregate_rows", "finish_active", "settle", "resume_dir", "group_metrics", "sweep_params",
]

log = logging.getLogger("repro.app.sweep")


SUMMARY_FILE = "summary.csv"


AGGREGATE_FILE = "aggregate.csv"


AGGREGATE_LONG_FILE = "aggregate_long.csv"


class _ProcessSweeps:
    """The multirun of this process: its open callback, and the outcome of the last one that
    finished. Hydra creates the callback; the CLI asks :func:`settle` / :func:`finish_active`."""

    def __init__(self) -> None:
        self.active: "SweepCallback | None" = None
        self.last: dict[str, Any] = {}


_SWEEPS = _ProcessSweeps()


def collect_jobs(sweep_dir: Path, sweep_id: str | None = None, since: float | None = None) -> list[dict]:
    """One record per job directory of this sweep: its ``job.json``, or an ``incomplete`` row
    for a directory Hydra created whose job never reported (killed worker)."""
    rows = []
    for d in sorted((p for p in Path(sweep_dir).iterdir() if p.is_dir()), key=lambda p: (len(p.name), p.name)):
        job = read_json(d / JOB_FILE)
        if job is not None and (sweep_id is None or job.get("sweep_id") == sweep_id):
            if job.get("status") == "running":
                job = dict(job, status="incomplete", error=f"process {job.get('pid')} ended without reporting")
            rows.append(job)
            continue
        overrides_file = d / ".hydra" / "overrides.yaml"
        if overrides_file.is_file() and (since is None or overrides_file.stat().st_mtime >= since - 1):
            overrides = yaml.safe_load(overrides_file.read_text()) or []
            rows.append({"status": "incomplete", "overrides": overrides, "output_dir": str(d),
                         "job_num": int(d.name) if d.name.isdigit() else None,
                         "error": "the job did not report (its process was killed?)"})
    return rows


def write_summary(rows: list[dict], path: Path) -> list[str]:
    """``summary.csv``: job, overrides (one column each), status, error, every metric."""
    keys = list(dict.fromkeys(parse_override(o)[0] for r in rows for o in r.get("overrides", [])))
    metric_names = list(dict.fromkeys(m for r in rows for m in (r.get("metrics") or {})))
    records = []
    for r in rows:
        ov = dict(parse_override(o) for o in r.get("overrides", []))
        rec = {"job": r.get("job_num"), "overrides": " ".join(r.get("overrides", [])), **{k: ov.get(k) for k in keys},
               "status": r.get("status"), "error": r.get("error", ""), "duration_s": r.get("duration_s"),
               "tracking_overhead_s": r.get("tracking_overhead_s"), "run_key": r.get("run_key"),
               "mlflow_run_id": r.get("mlflow_run_id"), "output_dir": r.get("output_dir"),
               "reused_from": r.get("reused_from", "")}
        metrics = r.get("metrics") or {}
        rec.update({m: metrics.get(m) for m in metric_names})
        records.append(rec)
    frame = pd.DataFrame(records)
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, lineterminator="\n")
    return keys


def aggregate_rows(rows: list[dict], group_keys: list[str] | None = None, *,
                   replicate_keys: Iterable[str] = DEFAULT_REPLICATE_KEYS):
    """Per group of overrides except replicates: n, mean, std and 95 % Student-t interval of
    the mean of every metric over the group's successful jobs (:func:`repro.stats.mean_interval`,
    clipped to the range of bounded metrics).

    Parameters
    ----------
    rows : list of dict
        One record per job (``overrides``, ``status``, ``metrics``), as :func:`collect_jobs`.
    group_keys : list of str, optional
        Override keys in column order (default: every key of ``rows``, first seen first).
    replicate_keys : iterable of str
        Override keys (fnmatch patterns) that repeat an experiment (``sweep.replicate_keys``);
        the rest name a group.

    Returns
    -------
    wide : DataFrame
        ``aggregate.csv``: one row per group -- ``overrides`` (the group's overrides as text), one
        column per override key, ``n_jobs``, ``n_failed``, then ``<metric>_n``, ``_mean``, ``_std``,
        ``_ci_low``, ``_ci_high`` for every metric (the layout ``repro report`` reads).
    long : DataFrame
        ``aggregate_long.csv``: the same numbers, one row per (group, metric).
    """
    replicate_keys = tuple(replicate_keys)
    if group_keys is None:
        group_keys = list(dict.fromkeys(parse_override(o)[0] for r in rows for o in r.get("overrides", [])))
    group_keys = [k for k in group_keys if not is_replicate_key(k, replicate_keys)]
    groups: dict[tuple, dict[str, Any]] = {}
    for r in rows:
        overrides = r.get("overrides", [])
        ov = dict(parse_override(o) for o in overrides)
        g = tuple(ov.get(k) for k in group_keys)
        entry = groups.setdefault(g, {"metrics": {}, "n_failed": 0, "n_jobs": 0, "overrides": [
            o for o in overrides if not is_replicate_key(parse_override(o)[0], replicate_keys)]})
        entry["n_jobs"] += 1
        if r.get("status") not in ("ok", "skipped"):
            entry["n_failed"] += 1
            continue
        for m, v in (r.get("metrics") or {}).items():
            if v is not None:
                entry["metrics"].setdefault(m, []).append(float(v))
    metric_names = list(dict.fromkeys(m for e in groups.values() for m in e["metrics"]))
    nan = lambda v: math.nan if v is None else v  # noqa: E731 -- CSV cells: empty either way
    wide, long = [], []
    for g, entry in groups.items():
        head = {"overrides": " ".join(entry["overrides"]), **dict(zip(group_keys, g)),
                "n_jobs": entry["n_jobs"], "n_failed": entry["n_failed"]}
        row = dict(head)
        for m in metric_names:
            s = mean_interval(entry["metrics"].get(m, []), bounds=metric_bounds(m))
            stat = {"n": s.n, "mean": nan(s.mean), "std": nan(s.sd), "ci_low": nan(s.low), "ci_high": nan(s.high)}
            row.update({f"{m}_{k}": v for k, v in stat.items()})
            if s.n:
                long.append({**head, "metric": m, **stat})
        wide.append(row)
    head_cols = ["overrides", *group_keys, "n_jobs", "n_failed"]
    wide_cols = head_cols + [f"{m}_{k}" for m in metric_names for k in ("n", "mean", "std", "ci_low", "ci_high")]
    long_cols = head_cols + ["metric", "n", "mean", "std", "ci_low", "ci_high"]
    return pd.DataFrame(wide, columns=wide_cols), pd.DataFrame(long, columns=long_cols)


def _planned_jobs(config) -> list[list[str]] | None:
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


def _sweep_key(config) -> str:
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
        name = f"{OmegaConf.select(config, 'experiment', default=None) or 'sweep'}-{_sweep_key(config)[:12]}"
    fixed = raw.split("${", 1)[0]
    root = Path(fixed) if fixed.endswith("/") else Path(fixed).parent
    return (root / _safe_name(str(name))).resolve()


def _use_dir(config, sweep_dir: Path) -> None:
    """Make the launcher and every job (whose config Hydra recomposes from
    ``hydra.overrides.hydra`` plus the job's overrides) use ``sweep_dir``."""
    with read_write(config), open_dict(config):
        config.hydra.sweep.dir = str(sweep_dir)
        # quoted: a path with a comma or a space would otherwise parse as a sweep or break
        config.hydra.overrides.hydra.append("hydra.sweep.dir='{}'".format(str(sweep_dir).replace("'", "\\'")))


def _group_metric_prefix(overrides: str, index: int) -> str:
    """MLflow-safe metric prefix of a group (keys allow letters, digits, ``_-. /``)."""
    label = re.sub(r"[^A-Za-z0-9_\-. /]+", "_", overrides.replace("=", "_")) if overrides else "all"
    return f"group{index}.{label[:120]}"


def group_metrics(wide: pd.DataFrame, metrics: Iterable[str] | None = None) -> dict[str, float]:
    """Per-group mean and 95 % interval (``<group>/<metric>_mean``, ``_ci_low``, ``_ci_high``,
    ``_n``) from :func:`aggregate_rows`' wide table, as MLflow metrics of the parent run."""
    out: dict[str, float] = {}
    names = [c[: -len("_mean")] for c in wide.columns if c.endswith("_mean")]
    if metrics is not None:
        names = [m for m in names if m in set(metrics)]
    records = wide.to_dict(orient="records")
    texts = [str(r.get("overrides") or "") if isinstance(r.get("overrides"), str) else "" for r in records]
    # name a group by what sets it apart: overrides every group shares are left out
    common = set.intersection(*(set(t.split()) for t in texts)) if len(texts) > 1 else set()
    for i, row in enumerate(records):
        prefix = _group_metric_prefix(" ".join(o for o in texts[i].split() if o not in common), i)
        out[f"{prefix}/n_jobs"] = float(row["n_jobs"])
        out[f"{prefix}/n_failed"] = float(row["n_failed"])
        for m in names:
            for stat in ("mean", "ci_low", "ci_high", "n"):
                v = row.get(f"{m}_{stat}")
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    out[f"{prefix}/{m}_{stat}"] = float(v)
    return out


def sweep_params(overrides: Iterable[str]) -> dict[str, str]:
    """The sweep's overrides as MLflow params of its parent run (``model.covariance_type`` ->
    ``full,diag``)."""
    return {k: v for k, v in (parse_override(o) for o in overrides)}


# Hydra's basic launcher (Hydra accepts only its own or hydra_plugins launchers): a resumed
# sweep with nothing left to compute runs its skipped jobs in the sweep's own process instead
# of starting workers, whose imports alone cost seconds each. Set by code, never composed.
_IN_PROCESS_LAUNCHER = "hydra._internal.core_plugins.basic_launcher.BasicLauncher"


def _nothing_left(config, planned: list[list[str]] | None, sweep_dir: Path) -> bool:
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


class SweepCallback(Callback):
    """Hydra callback: parent MLflow run, ``summary.csv`` / ``aggregate.csv`` of a multirun.

    Holds only plain data, so launchers can pickle it into their worker processes.
    """

    def __init__(self) -> None:
        self.state: dict[str, Any] = {}

    def on_multirun_start(self, config, **kwargs: Any) -> None:
        sweep_dir = resume_dir(config)
        if sweep_dir is None:
            sweep_dir = Path(str(config.hydra.sweep.dir))
        else:
            _use_dir(config, sweep_dir)
        resumed = (sweep_dir / SWEEP_FILE).is_file()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        overrides = list(config.hydra.overrides.task)
        self.state = {
            "sweep_id": uuid.uuid4().hex, "sweep_dir": str(sweep_dir), "started": time.time(),
            "sweep_key": _sweep_key(config), "overrides": overrides, "parent_run_id": None,
            "experiment": OmegaConf.select(config, "experiment"),
            "replicate_keys": list(OmegaConf.select(config, "sweep.replicate_keys", default=None)
                                   or DEFAULT_REPLICATE_KEYS),
            "resumed_in_place": resumed,
        }
        self.state["planned"] = _planned_jobs(config)
        if resumed:
            try:
                idle = _nothing_left(config, self.state["planned"], sweep_dir)
            except Exception as exc:  # only an optimisation: the jobs then find out themselves
                log.debug("could not check the sweep's earlier results: %s", exc)
                idle = False
            if idle:
                log.info("resume: all %d jobs of %s are done; checking them in this process", len(self.state["planned"]), sweep_dir)
                with read_write(config), open_dict(config):
                    config.hydra.launcher = {"_target_": _IN_PROCESS_LAUNCHER}
        write_json(self.state, sweep_dir / SWEEP_FILE)
        _SWEEPS.active = self
        # Hydra turns an exception in a callback into a warning and goes on, so failures here
        # are logged as errors; the jobs then run (and are tracked) without a parent run.
        try:
            tracking = OmegaConf.to_container(config.tracking, resolve=True) if "tracking" in config else {}
            if tracking.get("enabled"):
                self._open_parent(tracking, config)
                write_json(self.state, sweep_dir / SWEEP_FILE)
        except Exception as exc:
            log.error("sweep: could not open the parent MLflow run (%s: %s); jobs run without one",
                      type(exc).__name__, exc)

    def _open_parent(self, tracking: dict, config) -> None:
        uri = resolve_uri(tracking.get("uri"))
        client = get_client(uri, sqlite_wal=tracking.get("sqlite_wal", True))
        exp_id = experiment_id(client, uri, tracking["experiment_name"])
        reaped = reap_stale_runs(client, exp_id)
        if reaped:
            log.info("marked %d run(s) of killed processes KILLED", len(reaped))
        previous = client.search_runs(
            [exp_id], filter_string=f"tags.`repro.sweep_key` = '{self.state['sweep_key']}'",
            order_by=["attributes.start_time DESC"], max_results=1,
        )
        label = "sweep " + run_label(self.state["overrides"], self.state["experiment"], fallback="multirun")
        parent = RunTracker(uri, tracking["experiment_name"], label, sqlite_wal=tracking.get("sqlite_wal", True))
        tags = run_tags(overrides=self.state["overrides"], sweep_dir=self.state["sweep_dir"],
                        sweep_key=self.state["sweep_key"], sweep_id=self.state["sweep_id"], role="sweep",
                        launcher=str(config.hydra.launcher.get("_target_", "")).rsplit(".", 1)[-1])
        if len(previous) and previous[0].data.tags.get("repro.sweep_dir") == self.state["sweep_dir"]:
            # the same command in the same directory: this is the same sweep, resumed -- one
            # parent run, whose children the reused jobs already are
            parent.reopen(previous[0].info.run_id, tags)
            log.info("resuming sweep %s (MLflow parent run %s)", self.state["sweep_dir"], parent.run_id)
        else:
            if len(previous) and previous[0].info.status != "FINISHED":
                tags["repro.resumes"] = previous[0].info.run_id  # same command, another directory
            parent.start(sweep_params(self.state["overrides"]), tags)
        self.state.update(parent_run_id=parent.run_id, parent_run_name=parent.name, tracking_uri=uri,
                          experiment_name=tracking["experiment_name"], experiment_id=exp_id)

    def on_multirun_end(self, config, **kwargs: Any) -> None:
        try:
            self.finish()
        except Exception as exc:  # Hydra would only warn; the CLI retries and reports it
            log.error("sweep: writing the summary failed: %s: %s", type(exc).__name__, exc)

    def finish(self, interrupted: BaseException | None = None) -> dict[str, Any]:
        """Write summary/aggregate and end the parent run (also after an interrupted sweep)."""
        if not self.state:
            return {}
        sweep_dir = Path(self.state["sweep_dir"])
        rows = collect_jobs(sweep_dir, self.state["sweep_id"], since=self.state["started"])
        seen = {r.get("job_num") for r in rows}
        for num, overrides in enumerate(self.state.get("planned") or []):
            if num not in seen:  # an interrupted sweep: say which jobs never ran
                rows.append({"job_num": num, "overrides": overrides, "status": "not started",
                             "error": "the sweep stopped before this job started"})
        rows.sort(key=lambda r: (r.get("job_num") is None, r.get("job_num") or 0))
        keys = write_summary(rows, sweep_dir / SUMMARY_FILE)
        wide, long = aggregate_rows(rows, keys, replicate_keys=self.state.get("replicate_keys") or DEFAULT_REPLICATE_KEYS)
        for frame, name in ((wide, AGGREGATE_FILE), (long, AGGREGATE_LONG_FILE)):
            with atomic_path(sweep_dir / name) as tmp:
                frame.to_csv(tmp, index=False, lineterminator="\n")
        counts = {s: sum(r.get("status") == s for r in rows)
                  for s in ("ok", "skipped", "failed", "killed", "incomplete", "not started")}
        counts["not_started"] = counts.pop("not started")
        n_bad = counts["failed"] + counts["killed"] + counts["incomplete"] + counts["not_started"]
        outcome = {"sweep_dir": str(sweep_dir), "n_jobs": len(rows), **{f"n_{k}": v for k, v in counts.items()},
                   "n_bad": n_bad, "parent_run_id": self.state.get("parent_run_id"),
                   "interrupted": interrupted is not None, "wall_s": round(time.time() - self.state["started"], 3)}
        if self.state.get("parent_run_id"):
            try:
                self._close_parent(outcome, interrupted)
            except Exception as exc:  # the summary on disk and the exit status still stand
                log.error("sweep: could not close the parent MLflow run %s: %s", self.state["parent_run_id"], exc)
        _SWEEPS.last = dict(outcome)
        self.state = {}
        _SWEEPS.active = None
        log.info(
            "sweep done: %d jobs, %d ok, %d skipped (already done), %d failed%s%s -- %s, %s",
            len(rows), counts["ok"], counts["skipped"], counts["failed"],
            f", {counts['killed'] + counts['incomplete']} killed/incomplete" if counts["killed"] + counts["incomplete"] else "",
            f", {counts['not_started']} not started" if counts["not_started"] else "",
            sweep_dir / SUMMARY_FILE, sweep_dir / AGGREGATE_FILE,
        )
        return outcome

    def _close_parent(self, outcome: dict, interrupted: BaseException | None) -> None:
        parent = RunTracker(self.state["tracking_uri"], self.state["experiment_name"], "")
        parent.run_id = self.state["parent_run_id"]
        try:
            if interrupted is not None or outcome["n_incomplete"]:
                # workers killed before they could end their runs: mark those KILLED now
                client = get_client(self.state["tracking_uri"])
                reap_stale_runs(client, experiment_id(client, self.state["tracking_uri"], self.state["experiment_name"]))
            wide = pd.read_csv(Path(self.state["sweep_dir"]) / AGGREGATE_FILE)
            parent.log_metrics({**{k: v for k, v in outcome.items() if k.startswith("n_") or k == "wall_s"},
                                **group_metrics(wide)})
            client = get_client(self.state["tracking_uri"])
            sweep_dir = Path(self.state["sweep_dir"])
            for name in (SUMMARY_FILE, AGGREGATE_FILE, AGGREGATE_LONG_FILE):
                client.log_artifact(parent.run_id, str(sweep_dir / name))
        finally:
            if interrupted is not None:
                parent.end("KILLED", f"sweep interrupted: {type(interrupted).__name__} {interrupted}")
            elif outcome["n_bad"]:
                parent.end("FAILED", f"{outcome['n_bad']} of {outcome['n_jobs']} jobs did not succeed (see summary.csv)")
            else:
                parent.end("FINISHED")


def finish_active(interrupted: BaseException | None = None) -> dict[str, Any]:
    """Close the sweep of this process if one is open (the CLI calls it when Hydra is
    interrupted or raises before ``on_multirun_end``)."""
    if _SWEEPS.active is None:
        return {}
    try:
        return _SWEEPS.active.finish(interrupted)
    except Exception as exc:  # best effort: the original error is what the user must see
        log.warning("could not finish the sweep summary: %s", exc)
        return {}


def settle() -> dict[str, Any] | None:
    """After Hydra returns: the outcome of this process's multirun (``{}`` after a single run),
    finishing it first if ``on_multirun_end`` failed (Hydra only warns); ``None`` if its
    summary could not be written."""
    if _SWEEPS.active is not None:
        finish_active()
        if not _SWEEPS.last:
            return None
    outcome, _SWEEPS.last = _SWEEPS.last, {}
    return outcome
