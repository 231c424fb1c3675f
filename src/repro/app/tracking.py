"""MLflow tracking: one MLflow run per ``repro run``, nested under a sweep's parent run.

The only module that imports mlflow, and only inside functions: ``import mlflow`` costs about
a second, which ``repro --help`` and ``tracking=none`` runs should not pay.

What a run records (see docs/tracking.md):

* **params** -- the resolved config flattened to dotted keys (``model.covariance_type``); the
  paper's claim list is one digest param (its text is in the ``config.yaml`` artefact);
* **metrics** -- every scalar of results.json ``metrics`` plus stage timings, in one
  ``log_batch`` per stage (never one call per value: each call is a database transaction);
* **tags** -- git commit and dirty flag, dataset sha256, seed, the Hydra override string, run
  key, package versions, claim verdicts, host and pid (used to reap runs of killed processes);
* **artefacts** -- the run directory (config.yaml, results.json, features.csv, claims.md,
  model.json, em_trace.csv, figures, Hydra's .hydra/).

Status is honest: FINISHED only after the results were written and logged; FAILED with the
error text (tag ``repro.error`` and artefact ``error.txt``) when the pipeline raises; KILLED on
Ctrl-C / SIGTERM. A process killed with SIGKILL cannot report; its run stays RUNNING until the
next sweep start or single ``repro run`` on this host reaps it (:func:`reap_stale_runs`), which marks it KILLED.

A new SQLite store is created interrupt-safely (:func:`ensure_sqlite_store`): MLflow's schema
migrations (1.5-5 s) run on a temporary file that is renamed into place when complete, so a
Ctrl-C at any moment leaves either no store or a complete one. A half-migrated store found on
start (left by an older version, or another tool) is replaced when it holds no data, and
otherwise named in a one-line error with the fix.
"""
from __future__ import annotations

import fcntl
import json
import logging
import os
import socket
import sqlite3
import time
import traceback
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

from repro import paths, provenance
from repro.cache import digest
from repro.errors import ConfigError

__all__ = [
    "resolve_uri",
    "flatten",
    "git_state",
    "run_tags",
    "get_client",
    "experiment_id",
    "RunTracker",
    "reap_stale_runs",
    "run_label",
    "ensure_sqlite_store",
    "job_params",
    "dataset_input",
    "attach_report",
]

log = logging.getLogger("repro.app.tracking")

_MAX_PARAMS = 100  # MLflow's per-request limits
_MAX_TAGS = 100
_MAX_METRICS = 1000
_MAX_VALUE = 6000
_clients: dict[str, Any] = {}
_experiments: dict[tuple[str, str], str] = {}
_git: dict[str, Any] = {}


def resolve_uri(uri: str | None) -> str:
    """``uri``, else :func:`repro.paths.tracking_uri`."""
    return uri or paths.tracking_uri()


def _sqlite_path(uri: str) -> Path | None:
    if uri.startswith("sqlite:///"):
        return Path(uri[len("sqlite:///"):])
    return None


def flatten(obj: Any, prefix: str = "") -> dict[str, str]:
    """Dotted-key strings of a nested config (lists of scalars as JSON)."""
    out: dict[str, str] = {}
    if isinstance(obj, Mapping):
        for k, v in obj.items():
            key = f"{prefix}.{k}" if prefix else str(k)
            if key in _DIGESTED:
                # 13 claims x 10 fields would be 130 params of prose; one digest identifies them
                # (their text is in the config.yaml artefact).
                out[f"{key}_sha256"] = digest(v)[:16]
                out[f"{key}_n"] = str(len(v))
                continue
            out.update(flatten(v, key))
    elif isinstance(obj, (list, tuple)) and any(isinstance(v, (Mapping, list, tuple)) for v in obj):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}.{i}"))
    else:
        value = json.dumps(obj) if isinstance(obj, (list, tuple)) else ("null" if obj is None else str(obj))
        out[prefix] = value[:_MAX_VALUE]
    return out


_DIGESTED = ("paper.claims", "paper.interpretations")


def job_params(config: Mapping[str, Any]) -> dict[str, str]:
    """The params of a job's MLflow run: its resolved config flattened (:func:`flatten`),
    without the groups the job does not use -- ``robot.*`` unless ``robot.enabled``, ``video.*``
    unless the data are clips (``data.source=video``) or the detection probe runs."""
    data, video, robot = config.get("data") or {}, config.get("video") or {}, config.get("robot") or {}
    unused = set()
    if not robot.get("enabled"):
        unused.add("robot")
    if str(data.get("source")) != "video" and not video.get("detection_probe"):
        unused.add("video")
    return flatten({k: v for k, v in config.items() if k not in unused})


def dataset_input(sha256: str, *, name: str, source: str, context: str = "training"):
    """An MLflow dataset input naming a run's data by its sha256 (:attr:`results.json`
    ``dataset_sha256``). MLflow caps a dataset digest at 36 characters: the digest is the
    first 36 hex digits, the full sha256 is the profile and an input tag."""
    from mlflow.entities import Dataset, DatasetInput, InputTag

    dataset = Dataset(name=name, digest=sha256[:36], source_type="local" if "://" not in source else "url",
                      source=json.dumps({"uri": source}), profile=json.dumps({"sha256": sha256}))
    return DatasetInput(dataset, tags=[InputTag("mlflow.data.context", context), InputTag("repro.dataset_sha256", sha256)])


def git_state(root: str | os.PathLike | None = None) -> dict[str, str]:
    """Commit and dirty flag (:func:`repro.provenance.git_state`) as tag strings (memoised per
    process)."""
    if "state" not in _git:
        git = provenance.git_state(Path(root) if root is not None else None)
        _git["state"] = {
            "commit": git["commit"] or "unknown",
            "dirty": "unknown" if git["dirty"] is None else ("true" if git["dirty"] else "false"),
        }
    return dict(_git["state"])


def run_tags(*, overrides: list[str], run_dir: Path | None = None, **extra: Any) -> dict[str, Any]:
    """The tags every MLflow run of repro carries -- git commit and dirty flag, the override
    string, package versions, the run directory -- plus ``extra`` (``repro.<key>``; ``None``
    values are left out). Built here only, for job, sweep and ``repro robot`` runs alike."""
    git = git_state()
    tags: dict[str, Any] = {
        "mlflow.source.git.commit": git["commit"], "repro.git_dirty": git["dirty"],
        "repro.overrides": " ".join(overrides) or "(none)",
        **{f"version.{k}": v for k, v in provenance.package_versions().items()},
    }
    if run_dir is not None:
        tags["repro.run_dir"] = str(Path(run_dir).resolve())
    tags.update({f"repro.{k}": v for k, v in extra.items() if v is not None})
    return tags


@contextmanager
def _store_lock(uri: str) -> Iterator[None]:
    """Serialise the first opening of a SQLite store: two processes creating a new store
    would both run its schema migrations and one would fail."""
    path = _sqlite_path(uri)
    if path is None:
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(f"{path}.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


# Tables whose rows are a user's data: a half-migrated store holding none of them can be replaced.
_DATA_TABLES = ("runs", "registered_models", "logged_models", "trace_info")
_SQLITE_SIDE_FILES = ("-wal", "-shm", "-journal")


def _store_revision(path: Path) -> tuple[str | None, int]:
    """(alembic revision or None, rows of user data) of an existing SQLite file.

    Raises :class:`ConfigError` for a file that is not an SQLite database or holds tables that
    are not MLflow's.
    """
    try:
        con = sqlite3.connect(str(path), timeout=30)
        try:
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
            if tables and not tables & {"alembic_version", "experiments"}:
                raise ConfigError(
                    f"{path}: an SQLite database that is not an MLflow store (tables {sorted(tables)[:5]}); "
                    "point tracking.uri at another file"
                )
            revision = None
            if "alembic_version" in tables:
                row = con.execute("SELECT version_num FROM alembic_version").fetchone()
                revision = row[0] if row else None
            rows = sum(con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0] for t in _DATA_TABLES if t in tables)
            if "experiments" in tables:  # the Default experiment is created with every store
                rows += con.execute("SELECT COUNT(*) FROM experiments WHERE name != 'Default'").fetchone()[0]
        finally:
            con.close()
    except sqlite3.DatabaseError as exc:
        raise ConfigError(f"{path}: not a readable SQLite database ({exc}); point tracking.uri at another file") from exc
    return revision, rows


def _remove_sqlite_file(path: Path) -> None:
    # A stale -wal beside a new database file would be replayed into it: remove it with its file.
    for name in [path.name] + [path.name + s for s in _SQLITE_SIDE_FILES]:
        (path.parent / name).unlink(missing_ok=True)


def _create_sqlite_store(path: Path) -> None:
    """Create and migrate a new MLflow store at ``path`` via a temporary file and a rename."""
    from mlflow.store.tracking.sqlalchemy_store import SqlAlchemyStore
    from mlflow.tracking._tracking_service.utils import _get_sqlalchemy_store

    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    tmp_uri = f"sqlite:///{tmp}"
    engines = getattr(SqlAlchemyStore, "_engine_map", {})  # MLflow keeps one engine per URI
    try:
        store = _get_sqlalchemy_store(tmp_uri, None)  # migrates; the same defaults MLflow uses
        # Close every connection to the temporary name before the rename: a connection
        # surviving it would journal to the old name's side files.
        store.engine.dispose()
        engines.pop(tmp_uri, None)
        _remove_sqlite_file(path)
        os.rename(tmp, path)
    finally:
        engine = engines.pop(tmp_uri, None)
        if engine is not None:
            engine.dispose()
        _remove_sqlite_file(tmp)


def _remove_stale_temporaries(path: Path) -> None:
    """Temporary stores of processes that died while creating one (SIGKILL skips ``finally``)."""
    for tmp in path.parent.glob(f".{path.name}.tmp-*"):
        try:
            pid = int(tmp.name[len(f".{path.name}.tmp-"):].split("-")[0])
        except ValueError:
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            tmp.unlink(missing_ok=True)
        except PermissionError:
            pass


def ensure_sqlite_store(path: str | os.PathLike) -> None:
    """Make ``path`` a complete MLflow store, interrupt-safely; call with the store lock held.

    * absent, empty, or half-migrated without data: (re)created on a temporary file, migrated,
      then renamed into place, so an interrupt at any moment leaves no half-migrated store;
    * complete (schema at MLflow's head revision): left alone;
    * half-migrated or at another schema revision, holding runs or models: :class:`ConfigError`
      naming the file, both revisions and the fix, before anything is written.
    """
    from mlflow.store.db.utils import _get_latest_schema_revision

    path = Path(path)
    _remove_stale_temporaries(path)
    if path.is_file() and path.stat().st_size > 0:
        revision, rows = _store_revision(path)
        head = _get_latest_schema_revision()
        if revision == head:
            return
        if rows:
            raise ConfigError(
                f"{path}: MLflow store schema is at revision {revision or 'none'} but this MLflow expects {head}, "
                f"and it holds {rows} run(s)/model(s): back the file up, then run "
                f"`mlflow db upgrade sqlite:///{path}` (an interrupted upgrade needs the backup restored first), "
                "or point tracking.uri at a new file"
            )
        log.warning("%s: half-migrated MLflow store (schema revision %s, no runs): creating it anew", path, revision)
    elif path.exists() and not path.is_file():
        raise ConfigError(f"{path}: the MLflow store path is occupied by a directory; point tracking.uri at a file")
    _create_sqlite_store(path)


_sqlite_tuned = False


def _tune_sqlite() -> None:
    """Make every SQLite connection of this process commit without a full fsync
    (``synchronous=NORMAL``). Together with the WAL journal this turns each MLflow transaction
    from ~11 ms into ~1 ms, and lets a reader (``mlflow ui``) work while two jobs write. The
    database stays consistent after a crash of any process; only a power cut can lose the
    last transactions. Set ``tracking.sqlite_wal=false`` on network file systems, where WAL
    is unsafe."""
    global _sqlite_tuned
    if _sqlite_tuned:
        return
    import sqlite3

    from sqlalchemy import event
    from sqlalchemy.engine import Engine

    @event.listens_for(Engine, "connect")
    def _pragma(dbapi_connection, connection_record):  # pragma: no cover - trivial
        if isinstance(dbapi_connection, sqlite3.Connection):
            dbapi_connection.execute("PRAGMA synchronous=NORMAL")

    _sqlite_tuned = True


def _enable_wal(path: Path) -> None:
    import sqlite3

    try:
        con = sqlite3.connect(str(path), timeout=5)
        try:
            con.execute("PRAGMA journal_mode=WAL")  # persistent: stored in the database file
        finally:
            con.close()
    except sqlite3.Error as exc:  # an optimisation only
        log.debug("could not switch %s to WAL: %s", path, exc)


def get_client(uri: str, *, sqlite_wal: bool = True):
    """A cached :class:`mlflow.MlflowClient` for ``uri`` (one per process: opening a SQLite
    store imports and configures MLflow's ORM, ~1 s; a worker that runs many jobs pays it once).

    For an ``http(s)`` URI the request retries are capped (unless ``MLFLOW_HTTP_REQUEST_MAX_RETRIES``
    is set), so a server that is down fails a run in seconds rather than minutes.
    """
    if uri not in _clients:
        path = _sqlite_path(uri)
        if uri.startswith(("http://", "https://")):
            os.environ.setdefault("MLFLOW_HTTP_REQUEST_MAX_RETRIES", "2")
            os.environ.setdefault("MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR", "1")
        if path is not None and sqlite_wal:
            _tune_sqlite()
        with _store_lock(uri):
            from mlflow import MlflowClient

            if path is not None:
                ensure_sqlite_store(path)

            client = MlflowClient(tracking_uri=uri)
            client.search_experiments(max_results=1)  # open (and if new, migrate) the store now
            if path is not None and sqlite_wal:
                _enable_wal(path)
        _clients[uri] = client
    return _clients[uri]


def experiment_id(client, uri: str, name: str) -> str:
    """Id of experiment ``name``, created if missing (artefacts beside a SQLite store)."""
    cache_key = (uri, name)
    if cache_key in _experiments:
        return _experiments[cache_key]
    exp = client.get_experiment_by_name(name)
    if exp is None:
        path = _sqlite_path(uri)
        # MLflow's default artefact root is relative to the working directory; pin it next
        # to the database so runs from any directory keep their artefacts in one place.
        location = (path.parent / "mlartifacts" / name).as_uri() if path else None
        try:
            exp_id = client.create_experiment(name, artifact_location=location)
        except Exception:  # another process created it between our lookup and create
            exp = client.get_experiment_by_name(name)
            if exp is None:
                raise
            exp_id = exp.experiment_id
    else:
        exp_id = exp.experiment_id
    _experiments[cache_key] = exp_id
    return exp_id


def run_label(overrides: Iterable[str], experiment: str | None = None, fallback: str = "run") -> str:
    """Readable run name from the overrides that define the run (Hydra/tracking/cache ones left out)."""
    skip = ("hydra.", "hydra/", "tracking", "cache.", "sweep.", "experiment=")
    parts = [o for o in overrides if not o.lstrip("+~").startswith(skip)]
    label = " ".join(([experiment] if experiment else []) + parts) or fallback
    return label[:180]


def _batches(items: list, size: int) -> Iterator[list]:
    for i in range(0, len(items), size):
        yield items[i : i + size]


class RunTracker:
    """One MLflow run: created RUNNING at :meth:`start`, ended honestly by :meth:`end`.

    Parameters
    ----------
    uri : str
        Tracking URI.
    experiment : str
        Experiment name.
    label : str
        Readable part of the run name; ``-<first 12 hex digits of the run id>`` is appended,
        which makes the name unique (run ids are uuid4s).
    parent_run_id : str, optional
        Makes this a nested run (tag ``mlflow.parentRunId``).
    reap_stale : bool, default False
        Before creating the run, mark KILLED the experiment's RUNNING runs of processes that
        no longer exist on this host (:func:`reap_stale_runs`): a single ``repro run`` cleans
        up after a SIGKILLed one, as a sweep start does.
    """

    def __init__(self, uri: str, experiment: str, label: str, *, parent_run_id: str | None = None,
                 sqlite_wal: bool = True, reap_stale: bool = False):
        self.reap_stale = reap_stale
        self.uri = uri
        self.sqlite_wal = sqlite_wal
        self.experiment = experiment
        self.label = label
        self.parent_run_id = parent_run_id
        self.run_id: str | None = None
        self.experiment_id: str | None = None
        self.name: str | None = None
        self.overhead_s = 0.0
        """Seconds spent in tracking calls (import, store, logging, artefacts)."""
        self.ended: str | None = None

    # Every public call adds its wall time to the overhead figure the benchmark reports.
    def _timed(self, fn, *args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.overhead_s += time.perf_counter() - start

    def start(self, params: Mapping[str, str], tags: Mapping[str, str]) -> "RunTracker":
        return self._timed(self._start, params, tags)

    def _start(self, params, tags):
        from mlflow.entities import Param, RunTag

        client = get_client(self.uri, sqlite_wal=self.sqlite_wal)
        exp_id = experiment_id(client, self.uri, self.experiment)
        if self.reap_stale:
            reaped = reap_stale_runs(client, exp_id)
            if reaped:
                log.info("marked %d run(s) of killed processes KILLED", len(reaped))
        base_tags = {"repro.host": socket.gethostname(), "repro.pid": str(os.getpid())}
        if self.parent_run_id:
            base_tags["mlflow.parentRunId"] = self.parent_run_id
        self.experiment_id = exp_id
        run = client.create_run(exp_id, run_name=self.label, tags=base_tags)
        self.run_id = run.info.run_id
        self.name = f"{self.label}-{self.run_id[:12]}"
        all_tags = [RunTag("mlflow.runName", self.name)] + [
            RunTag(k, str(v)[:_MAX_VALUE]) for k, v in tags.items()
        ]
        all_params = [Param(k[:250], v) for k, v in params.items()]
        # One transaction for the first 100 params and tags, further ones only if needed.
        p_batches = list(_batches(all_params, _MAX_PARAMS)) or [[]]
        t_batches = list(_batches(all_tags, _MAX_TAGS)) or [[]]
        for i in range(max(len(p_batches), len(t_batches))):
            client.log_batch(
                self.run_id,
                params=p_batches[i] if i < len(p_batches) else [],
                tags=t_batches[i] if i < len(t_batches) else [],
            )
        return self

    def reopen(self, run_id: str, tags: Mapping[str, str]) -> "RunTracker":
        """Continue an existing run (a resumed sweep's parent): RUNNING again, owned by this
        process (``repro.pid``, so :func:`reap_stale_runs` judges it by this process), ``tags`` updated."""
        return self._timed(self._reopen, run_id, tags)

    def _reopen(self, run_id, tags):
        from mlflow.entities import RunTag

        client = get_client(self.uri, sqlite_wal=self.sqlite_wal)
        run = client.get_run(run_id)
        self.run_id, self.experiment_id = run_id, run.info.experiment_id
        self.name = run.data.tags.get("mlflow.runName") or run.info.run_name
        client.update_run(run_id, status="RUNNING")
        own = {"repro.host": socket.gethostname(), "repro.pid": str(os.getpid())}
        items = [RunTag(k, str(v)[:_MAX_VALUE]) for k, v in {**tags, **own}.items()]
        for batch in _batches(items, _MAX_TAGS):
            client.log_batch(run_id, tags=batch)
        if "repro.error" in run.data.tags:  # the error of the attempt this one resumes
            client.delete_tag(run_id, "repro.error")
        return self

    def supersede(self, run_id: str) -> None:
        """Soft-delete ``run_id`` (restorable with ``mlflow runs restore``), tagged
        ``repro.superseded_by`` this run: a job rerun in place replaces its earlier run, so a
        sweep directory has one run per job."""
        def go():
            client = get_client(self.uri)
            try:
                client.set_tag(run_id, "repro.superseded_by", self.run_id)
                client.delete_run(run_id)
            except Exception as exc:  # already deleted, or never in this store
                log.info("could not retire the earlier run %s: %s", run_id, exc)
        self._timed(go)

    def log_dataset(self, sha256: str, *, name: str, source: str) -> None:
        """Record the run's dataset (:func:`dataset_input`) with ``log_inputs``."""
        self._timed(lambda: get_client(self.uri).log_inputs(self.run_id, [dataset_input(sha256, name=name, source=source)]))

    def log_metrics(self, metrics: Mapping[str, Any], tags: Mapping[str, str] | None = None) -> None:
        """Log scalar metrics (None skipped, bools as 0/1) and tags, in as few batches as allowed."""
        self._timed(self._log_metrics, metrics, tags or {})

    def _log_metrics(self, metrics, tags):
        from mlflow.entities import Metric, RunTag

        now = int(time.time() * 1000)
        items = [
            Metric(k[:250], float(v), now, 0) for k, v in metrics.items()
            if v is not None and isinstance(v, (int, float)) and not isinstance(v, str)
        ]
        tag_items = [RunTag(k, str(v)[:_MAX_VALUE]) for k, v in tags.items()]
        client = get_client(self.uri)
        m_batches = list(_batches(items, _MAX_METRICS)) or [[]]
        t_batches = list(_batches(tag_items, _MAX_TAGS)) or [[]]
        for i in range(max(len(m_batches), len(t_batches))):
            client.log_batch(self.run_id, metrics=m_batches[i] if i < len(m_batches) else [],
                             tags=t_batches[i] if i < len(t_batches) else [])

    def log_artifacts(self, directory: str | os.PathLike) -> None:
        self._timed(self._log_artifacts, directory)

    def _log_artifacts(self, directory, exclude=("job.json",)):
        # job.json is rewritten after the run ends (final status, overhead), so a copy taken
        # now would say "running"; temporary files of atomic writes are skipped too.
        directory = Path(directory)
        if not directory.is_dir():
            return
        client = get_client(self.uri)
        for path in sorted(directory.iterdir()):
            if path.name in exclude or ".tmp-" in path.name:
                continue
            if path.is_dir():
                client.log_artifacts(self.run_id, str(path), artifact_path=path.name)
            else:
                client.log_artifact(self.run_id, str(path))

    def log_text(self, text: str, name: str) -> None:
        self._timed(lambda: get_client(self.uri).log_text(self.run_id, text, name))

    def end(self, status: str = "FINISHED", error: BaseException | str | None = None) -> None:
        """Terminate the run; ``error`` (FAILED / KILLED) is stored as tag and ``error.txt``."""
        if self.run_id is None or self.ended:
            return
        self._timed(self._end, status, error)

    def _end(self, status, error):
        client = get_client(self.uri)
        if error is not None:
            text = error if isinstance(error, str) else "".join(
                traceback.format_exception(type(error), error, error.__traceback__)
            )
            summary = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
            try:
                client.set_tag(self.run_id, "repro.error", summary[:_MAX_VALUE] or type(error).__name__)
                client.log_text(self.run_id, text, "error.txt")
            except Exception as exc:  # the status below matters more than the text
                log.warning("could not record the error of run %s: %s", self.run_id, exc)
        client.set_terminated(self.run_id, status=status)
        self.ended = status


def attach_report(run: Mapping[str, str], files: Iterable[str | os.PathLike], *, artifact_path: str = "report") -> None:
    """Log report files as artefacts (under ``report/``) of an existing run.

    ``run`` is the record the report found (``run_id``, ``tracking_uri``: a job's ``job.json``
    or a sweep's ``sweep.json``); a :class:`ConfigError` names the store if it is unreachable.
    """
    uri = run.get("tracking_uri") or resolve_uri(None)
    try:
        client = get_client(uri)
        for path in files:
            client.log_artifact(run["run_id"], str(path), artifact_path=artifact_path)
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(f"tracking: cannot attach the report to MLflow run {run['run_id']} at {uri}: "
                          f"{type(exc).__name__}: {exc}") from exc


def reap_stale_runs(client, exp_id: str) -> list[str]:
    """Mark KILLED the RUNNING runs whose process (on this host) no longer exists.

    A SIGKILLed sweep cannot end its runs; the next sweep start calls this so that MLflow
    shows them KILLED rather than forever RUNNING. Runs of other hosts, and of processes
    that are alive, are left alone.
    """
    host = socket.gethostname()
    reaped = []
    runs = client.search_runs([exp_id], filter_string="attributes.status = 'RUNNING'", max_results=1000)
    for run in runs:
        tags = run.data.tags
        if tags.get("repro.host") != host:
            continue
        try:
            pid = int(tags.get("repro.pid", ""))
        except ValueError:
            continue
        try:
            os.kill(pid, 0)
            continue  # alive
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        client.set_tag(run.info.run_id, "repro.error", f"process {pid} ended without closing the run (killed)")
        client.set_terminated(run.info.run_id, status="KILLED")
        reaped.append(run.info.run_id)
    return reaped


@contextmanager
def tracked_command(cfg, *, label: str, params: Mapping[str, str], tags: Mapping[str, str],
                    out_dir: str | os.PathLike):
    """One MLflow run around a non-pipeline command (e.g. ``repro robot``), ended honestly.

    ``cfg`` is a :class:`repro.config.TrackingConfig`; with ``cfg.enabled`` false nothing is
    logged and ``None`` is yielded. The run is FINISHED (after the files of ``out_dir`` are
    logged as artefacts) only if the body returns; an exception ends it FAILED with the error,
    Ctrl-C ends it KILLED.
    """
    if not cfg.enabled:
        yield None
        return
    tracker = RunTracker(resolve_uri(cfg.uri), cfg.experiment_name, cfg.run_name or label, sqlite_wal=cfg.sqlite_wal)
    tracker.start(params, tags)
    try:
        yield tracker
    except KeyboardInterrupt:
        tracker.end("KILLED", "interrupted (SIGINT)")
        raise
    except BaseException as exc:
        tracker.end("FAILED", exc)
        raise
    if cfg.log_artifacts:
        tracker.log_artifacts(out_dir)
    tracker.end("FINISHED")
