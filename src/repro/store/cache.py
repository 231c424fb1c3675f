"""Content-hash cache of stage outputs: dataset, features, fitted model, evaluation.

Stages: ``data``, ``features``, ``model``, ``evaluation`` (silhouettes, baselines, folds) and
``notes`` (the reviewer notes' extra fits), ``outputs`` (the text of deterministic run files
such as features.csv); ``run`` holds the
resume index (run key -> directory of a finished run, see :mod:`repro.app.jobs`).

An entry's key is the sha256 of

* the stage name and its *code version* -- a hash of the source of every module the stage's
  computation can reach by imports, plus the versions of numpy/scipy/scikit-learn/pandas
  (:func:`repro.store.cache_keys.code_version`), so editing the generator invalidates cached datasets
  without anyone remembering to bump a number;
* the stage's resolved config (canonical JSON);
* the keys of the stage's inputs (a feature entry names the dataset entry it was computed from,
  a dataset read from a file names the file's sha256).

Keys are :mod:`repro.store.cache_keys` (re-exported here: most callers import them from this module),
an entry's files :mod:`repro.store.cache_entry`; this module is the store around them.

So an ablation of the voting rule reuses the dataset, features and fitted GMM of the run
before it, and only the voting-dependent part is recomputed.

Layout: ``<root>/<stage>/<key[:2]>/<key>/`` holding ``*.npy`` arrays, ``*.parquet`` frames,
``data.json`` and ``manifest.json`` (the sha256 and size of every file). No pickle anywhere:
arrays are read with ``allow_pickle=False``. An entry is assembled in a temporary directory and
renamed into place in one step, so a reader sees a complete entry or none; two processes that
build the same entry at once both succeed and one copy wins. An entry that fails its manifest
check (truncated, edited, half-deleted) is removed and rebuilt, with a warning.

Inspecting, clearing and pruning the store: :mod:`repro.store.cache_upkeep`.

This module imports neither Hydra nor MLflow.
"""
from __future__ import annotations

import json
import logging
import os
import shutil
import time
import uuid
from pathlib import Path
from typing import Any, Mapping

from repro import paths
from repro.store.cache_entry import CacheEntry, read_entry, write_entry_files
from repro.store.cache_keys import STAGES, canonical_json, code_version, digest, file_sha256, stage_modules
from repro.store.cache_upkeep import WARN_BYTES, CacheUpkeep, parse_size
from repro.errors import ConfigError, io_operation

__all__ = [
    "STAGES",
    "StageCache",
    "CacheEntry",
    "canonical_json",
    "digest",
    "code_version",
    "stage_modules",
    "file_sha256",
    "WARN_BYTES",
    "parse_size",
]

log = logging.getLogger("repro.store.cache")

class StageCache(CacheUpkeep):
    """Stage outputs on disk, addressed by content keys.

    Parameters
    ----------
    root : path-like or None
        Cache directory (``None``: :func:`repro.paths.cache_dir`).
    enabled : bool
        ``False``: every lookup misses and nothing is written (``cache.enabled=false``).
    verify : bool
        Check each file's sha256 against the manifest when loading (a size check is always made).
    """

    def __init__(self, root: str | os.PathLike | None = None, *, enabled: bool = True, verify: bool = True):
        self.root = Path(root) if root is not None else paths.cache_dir()
        self.enabled = enabled
        self.verify = verify
        self.events: list[dict[str, Any]] = []
        """One record per lookup in this process: stage, key, hit, seconds."""

    @classmethod
    def from_config(cls, settings: Any) -> "StageCache":
        """The cache a run's ``cache`` config asks for (a :class:`repro.config.CacheConfig`:
        ``dir``, ``enabled``, ``verify``): the one way a run builds its cache."""
        return cls(settings.dir, enabled=settings.enabled, verify=settings.verify)

    # ------------------------------------------------------------------ keys

    def key(self, stage: str, config: Any, inputs: Mapping[str, str] | None = None, *, code: str | None = None) -> str:
        """Key of a stage's output: hash of stage, code version, config and input keys.

        ``code``: the code version (:func:`repro.store.cache_keys.code_version` of the stage's
        modules, as :func:`repro.run.stages.cached_stage` passes it); ``None``: the whole package's,
        which any edit changes."""
        if stage not in STAGES:
            raise ValueError(f"unknown stage '{stage}'; known: {sorted(STAGES)}")
        return digest(stage, code if code is not None else code_version(), config, dict(inputs or {}))

    def path(self, stage: str, key: str) -> Path:
        return self.root / stage / key[:2] / key

    def check_root(self, *, must_exist: bool) -> None:
        """Refuse a root that is a file (or anything but a directory), or -- ``must_exist``, a
        directory the user named -- one that does not exist: ``clear`` or ``info`` would report
        0 entries of a cache that is not there (a typo) as if it had been emptied."""
        if self.root.is_dir():
            return
        if self.root.exists() or self.root.is_symlink():
            raise ConfigError(f"{self.root}: is not a directory; expected the stage cache's directory")
        if must_exist:
            raise ConfigError(f"{self.root}: no such directory; expected the stage cache's directory "
                              "(cache.dir of a run, or $REPRO_CACHE_DIR)")

    # ------------------------------------------------------------------ read

    def load(self, stage: str, key: str) -> CacheEntry | None:
        """The entry, or ``None`` if absent, disabled or corrupt (a corrupt entry is removed)."""
        if not self.enabled:
            return None
        start = time.perf_counter()
        path = self.path(stage, key)
        entry = None
        if (path / "manifest.json").is_file():
            try:
                entry = read_entry(path, verify=self.verify)
            except Exception as exc:  # any defect means: do not trust it, rebuild it
                log.warning("cache: %s entry %s is corrupt (%s); removing it and rebuilding", stage, key[:12], exc)
                self._remove(path)
                entry = None
            else:
                self._touch(path)
        self.events.append({"stage": stage, "key": key, "hit": entry is not None,
                            "seconds": time.perf_counter() - start})
        return entry

    # ------------------------------------------------------------------ write

    def store(self, stage: str, key: str, entry: CacheEntry, *, describe: Any = None, code: str | None = None) -> None:
        """Write an entry atomically (temp directory + rename); a concurrent writer may win.

        ``code``: the code version the key was made with, recorded in the manifest (``None``:
        the whole package's, as for ``run``). A failed write (disk full, read-only, a file in
        the way) leaves no entry and raises a :class:`~repro.errors.StorageError` naming the
        entry's directory and the reason."""
        if not self.enabled:
            return
        final = self.path(stage, key)
        if (final / "manifest.json").is_file():
            return
        with io_operation(f"store the {stage} stage's cache entry", final):
            self._store(stage, key, entry, final, describe, code)

    def _store(self, stage: str, key: str, entry: CacheEntry, final: Path, describe: Any, code: str | None) -> None:
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = final.parent / f".tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp.mkdir()
        try:
            files = write_entry_files(tmp, entry)
            manifest = {
                "stage": stage, "key": key, "code_version": code if code is not None else code_version(),
                "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "files": files, "describe": describe,
            }
            # The manifest is written last: a directory without one is never read.
            (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1, default=str))
            try:
                os.rename(tmp, final)
            except OSError:
                if not (final / "manifest.json").is_file():
                    # a corrupt leftover under the final name: replace it
                    self._remove(final)
                    os.rename(tmp, final)
                # else another process stored the same entry first; keep theirs
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    @staticmethod
    def _touch(path: Path) -> None:
        """Record a hit as the entry directory's mtime (what ``prune`` orders by); a read-only
        cache is still read."""
        try:
            os.utime(path)
        except OSError:
            pass

    def discard(self, stage: str, key: str) -> None:
        """Remove one entry (e.g. a resume pointer whose run directory is gone)."""
        self._remove(self.path(stage, key))

    def _remove(self, path: Path) -> None:
        # Rename first so that a half-removed entry is never visible under its key.
        trash = path.parent / f".trash-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        try:
            os.rename(path, trash)
        except OSError:
            return
        shutil.rmtree(trash, ignore_errors=True)
