"""One cached stage: look the stage's output up by its content key, else compute and store it.

Every cached step of a run (data, features, model, evaluation, reviewer notes, the text of
deterministic output files) goes through :func:`cached_stage`, which does the same five things
in one place: form the key from the stage's config and its inputs' keys, load, on a miss
compute, store, and record ``{"key", "hit"}`` for results.json's ``cache`` section.

The key's code version is derived from ``compute`` itself: the module that defines it and every
module reachable from there by imports (:func:`repro.store.cache_keys.stage_modules`,
:func:`repro.store.cache_keys.code_version`), so no stage names its code anywhere else. The function
computing a stage must therefore live in (or import) every module whose code decides the
stage's output, and whatever it takes from another stage must be decided by its own key: that
stage's key among ``inputs``, or that stage's config and code (the reviewer notes quote the
evaluation's metrics: their key holds the whole run config, and :mod:`repro.run.pipeline`, which
defines their computation, imports the evaluation). ``tests/test_cache_keys.py`` traces every
stage of a small run and checks that the code it executes lies inside its version. Code that runs without being imported (a script started as a
subprocess, such as the MediaPipe worker) is not seen: such sources are not cached.
"""
from __future__ import annotations

import logging
import time
from typing import Any, Callable, Mapping, TypeVar

from repro.store.cache import CacheEntry, StageCache, code_version, stage_modules

__all__ = ["cached_stage", "timed"]

log = logging.getLogger("repro.run.pipeline")

T = TypeVar("T")


def cached_stage(
    cache: StageCache | None,
    stage: str,
    *,
    config: Any,
    inputs: Mapping[str, str | None],
    compute: Callable[[], T],
    save: Callable[[T], CacheEntry],
    load: Callable[[CacheEntry], T],
    record: dict[str, dict[str, Any]] | None = None,
    describe: Any = None,
) -> T:
    """The output of ``stage``, from ``cache`` when an entry with its key exists.

    Parameters
    ----------
    cache : StageCache or None
        ``None``: compute, no key (the stage is recorded as not cacheable).
    stage : str
        A stage of :data:`repro.store.cache.STAGES`.
    config : JSON-able
        Everything of the config the stage's output depends on.
    inputs : mapping of str to str or None
        Keys of the stage's inputs (an upstream stage's key, a file's sha256). An input
        without a key (``None``: not cacheable upstream) makes this stage not cacheable too.
    compute, save, load : callables
        The stage itself (its module's import graph is the stage's code version); its output to
        a :class:`~repro.store.cache.CacheEntry`; and back.
    record : dict, optional
        Receives ``record[stage] = {"key": key or None, "hit": bool}``.
    describe : JSON-able, optional
        Shown by ``repro cache info``.
    """
    key = code = None
    if cache is not None and all(v is not None for v in inputs.values()):
        code = code_version(stage_modules(compute))
        key = cache.key(stage, config, dict(inputs), code=code)
    entry = cache.load(stage, key) if key else None
    if entry is not None:
        value = load(entry)
    else:
        value = compute()
        if key:
            cache.store(stage, key, save(value), describe=describe, code=code)
    if record is not None:
        record[stage] = {"key": key, "hit": entry is not None}
    return value


class timed:
    """Context manager: ``timings[stage]`` = seconds the block took (logged when it succeeds)."""

    def __init__(self, timings: dict[str, float], stage: str):
        self.timings, self.stage = timings, stage

    def __enter__(self) -> "timed":
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.timings[self.stage] = time.perf_counter() - self.start
        if exc[0] is None:
            log.info("[%s] done in %.2f s", self.stage, self.timings[self.stage])
