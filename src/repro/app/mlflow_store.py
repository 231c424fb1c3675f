"""The MLflow store of a tracking URI: opened once per process, created interrupt-safely.

A new SQLite store is created interrupt-safely (:func:`ensure_sqlite_store`): MLflow's schema
migrations (1.5-5 s) run on a temporary file that is renamed into place when complete, so a
Ctrl-C at any moment leaves either no store or a complete one. A half-migrated store found on
start (left by an older version, or another tool) is replaced when it holds no data, and
otherwise named in a one-line error with the fix.
"""
from __future__ import annotations

import fcntl
import functools
import logging
import os
import re
import sqlite3
import uuid
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from repro import paths
from repro.errors import ConfigError

__all__ = ["NETWORK_FILE_SYSTEMS", "resolve_uri", "sqlite_path", "check_store", "ensure_sqlite_store", "file_system",
           "get_client", "experiment_id"]

log = logging.getLogger("repro.app.tracking")

_clients: dict[str, Any] = {}
_experiments: dict[tuple[str, str], str] = {}


def resolve_uri(uri: str | None) -> str:
    """``uri``, else :func:`repro.paths.tracking_uri`."""
    return uri or paths.tracking_uri()


def sqlite_path(uri: str) -> Path | None:
    """The database file of a ``sqlite:///`` URI, else None."""
    if uri.startswith("sqlite:///"):
        return Path(uri[len("sqlite:///"):])
    return None


@contextmanager
def _store_lock(uri: str) -> Iterator[None]:
    """Serialise the first opening of a SQLite store: two processes creating a new store
    would both run its schema migrations and one would fail."""
    path = sqlite_path(uri)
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


def _store_revision(path: Path, head: str) -> tuple[str | None, int]:
    """(alembic revision or None, rows of user data) of an existing SQLite file; the rows are
    counted only for a store not at revision ``head`` (0 otherwise: nothing reads them then).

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
            rows = 0 if revision == head else sum(
                con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0] for t in _DATA_TABLES if t in tables)
            if "experiments" in tables and revision != head:  # the Default experiment is in every store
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


@functools.cache
def _head_revision() -> str:
    """MLflow's newest schema revision, read from its migration scripts without importing mlflow
    (which costs 1-2 s that a run would pay before its work): the one revision no other script
    names as its ``down_revision``; MLflow's own answer if the scripts say anything else."""
    import importlib.util
    import re

    spec = importlib.util.find_spec("mlflow")
    versions = Path(next(iter(spec.submodule_search_locations))) / "store" / "db_migrations" / "versions"
    revisions, parents = set(), set()
    for script in versions.glob("*.py"):
        text = script.read_text()
        revisions.update(re.findall(r'^revision\s*=\s*["\']([0-9a-f]+)["\']', text, re.M))
        for line in re.findall(r"^down_revision\s*=\s*(.+)$", text, re.M):
            parents.update(re.findall(r'["\']([0-9a-f]+)["\']', line))
    heads = revisions - parents
    if len(heads) == 1:
        return heads.pop()
    from mlflow.store.db.utils import _get_latest_schema_revision

    return _get_latest_schema_revision()


def _existing_store(path: Path) -> bool:
    """Whether ``path`` is a complete MLflow store (False: absent, empty, or half-migrated
    without data, so it may be created anew); :class:`ConfigError` naming the file and the fix
    for one that must not be touched."""
    if path.is_file() and path.stat().st_size > 0:
        head = _head_revision()
        revision, rows = _store_revision(path, head)
        if revision == head:
            return True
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
    return False


NETWORK_FILE_SYSTEMS = ("nfs", "nfs4", "cifs", "smb", "smb2", "smb3", "smbfs", "lustre", "gpfs", "beegfs", "ceph",
                        "glusterfs", "fuse.glusterfs", "fuse.sshfs", "fuse.s3fs", "9p", "afs", "ocfs2", "gfs2")
"""File-system types (``/proc/mounts``' third field) on which SQLite's WAL journal is unsafe: its
shared-memory index needs every process on one host (sqlite.org/wal.html)."""


def _unescape_mount(field: str) -> str:
    # /proc/mounts writes space, tab, newline and backslash in a path as octal escapes
    return re.sub(r"\\([0-7]{3})", lambda m: chr(int(m.group(1), 8)), field)


def file_system(path: str | os.PathLike, mounts: str | None = None) -> tuple[str, str] | None:
    """(type, mount point) of the file system holding ``path`` (or, if it does not exist yet,
    its nearest existing parent): the longest mount point of ``mounts`` (the text of
    ``/proc/mounts``, read when None) containing it; None where no mounts table can be read."""
    if mounts is None:
        try:
            mounts = Path("/proc/mounts").read_text()
        except OSError:
            return None
    target, tail = Path(os.path.abspath(path)), []
    while not target.exists() and target != target.parent:  # symlinks resolved where they exist
        target, tail = target.parent, [target.name, *tail]
    target = target.resolve().joinpath(*tail)
    best: tuple[str, str] | None = None
    for line in mounts.splitlines():
        fields = line.split()
        if len(fields) < 3:
            continue
        point = _unescape_mount(fields[1])
        if (target == Path(point) or Path(point) in target.parents) and (best is None or len(point) > len(best[1])):
            best = (fields[2], point)
    return best


def check_store(uri: str, *, sqlite_wal: bool = True, mounts: str | None = None) -> None:
    """Refuse, before a run does any work, a SQLite store it could never log to (another
    schema revision holding runs, not an MLflow store, a directory) or must not (WAL journaling
    on a network file system, :data:`NETWORK_FILE_SYSTEMS`): a :class:`ConfigError` naming the
    file. Without WAL such a store is allowed with a warning. A store that is absent (created
    when the run logs) or a server (which may be away now and back later) passes.
    ``mounts``: the mounts table to read (default ``/proc/mounts``)."""
    path = sqlite_path(uri)
    if path is None:
        return
    where = file_system(path, mounts)
    if where is not None and where[0] in NETWORK_FILE_SYSTEMS:
        if sqlite_wal:
            raise ConfigError(
                f"{path}: the SQLite tracking store is on a network file system ({where[0]} mounted at {where[1]}), "
                "where SQLite's WAL journal is unsafe: expected an mlflow server (tracking.uri=http://HOST:PORT, the "
                "cluster default, docs/cluster.md), a store on a local disk, or tracking.sqlite_wal=false")
        log.warning("%s: SQLite tracking store on a network file system (%s at %s): concurrent writers may still "
                    "corrupt it; an mlflow server is the safe choice (docs/cluster.md)", path, where[0], where[1])
    _existing_store(path)


def ensure_sqlite_store(path: str | os.PathLike) -> None:
    """Make ``path`` a complete MLflow store, interrupt-safely; call with the store lock held.

    * absent, empty, or half-migrated without data: (re)created on a temporary file, migrated,
      then renamed into place, so an interrupt at any moment leaves no half-migrated store;
    * complete (schema at MLflow's head revision): left alone;
    * half-migrated or at another schema revision, holding runs or models: :class:`ConfigError`
      naming the file, both revisions and the fix, before anything is written.
    """
    path = Path(path)
    _remove_stale_temporaries(path)
    if not _existing_store(path):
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
    """
    if uri not in _clients:
        path = sqlite_path(uri)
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
        path = sqlite_path(uri)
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
