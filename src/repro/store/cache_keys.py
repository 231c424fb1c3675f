"""Content keys of the stage cache: canonical JSON, digests, file hashes, and each stage's code version.

An entry's key (:meth:`repro.store.cache.StageCache.key`) is the sha256 of the stage name, its *code
version*, its resolved config (canonical JSON) and the keys of its inputs.

A stage's code version is derived, not listed: the sha256 of the source of every module of the
package that the stage's computation can run -- the module that defines the function computing
it (:func:`stage_modules`, the ``compute`` given to :func:`repro.run.stages.cached_stage`) and every
module reachable from it by imports (:class:`repro.store.import_graph.ImportGraph`: transitive, lazy
imports inside functions included, parent packages' ``__init__`` too) -- plus the versions of
numpy/scipy/scikit-learn/pandas. Editing any code a stage can reach invalidates its entries
without anyone remembering to bump a number or to keep a list. The ``run`` stage (a finished
run reused whole, :func:`repro.run.experiment.run_key`) is versioned by every module of the package.

Versions are computed once per process (about 30 ms CPU for every stage, ``benchmarks/cache.py``).
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from importlib import metadata
from typing import Any, Callable, Iterable

from repro import paths
from repro.store.import_graph import ImportGraph

__all__ = ["STAGES", "canonical_json", "digest", "code_version", "stage_modules", "file_sha256"]

STAGES = ("data", "features", "model", "evaluation", "notes", "outputs", "robot", "robot_filmstrips", "run")
"""The cached stages (a stage's entries live in ``<cache>/<stage>/``). What each one's code is
comes from the function that computes it (:func:`stage_modules`), except ``run``: the whole package."""

_LIBRARIES = ("numpy", "scipy", "scikit-learn", "pandas")
_graph: ImportGraph | None = None
_code_versions: dict[frozenset[str] | None, str] = {}


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no whitespace: equal configs give equal strings."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)


def digest(*parts: Any) -> str:
    """sha256 hex of the canonical JSON of ``parts``."""
    return hashlib.sha256(canonical_json(list(parts)).encode()).hexdigest()


def _package_graph() -> ImportGraph:
    global _graph
    if _graph is None:
        _graph = ImportGraph(paths.package_dir())
    return _graph


def stage_modules(compute: Callable[..., Any], graph: ImportGraph | None = None) -> tuple[str, ...]:
    """The module(s) whose import graph decides what ``compute`` computes: the one defining it
    (through :func:`functools.partial` and bound methods).

    A function defined outside the package is refused: its code could change without the key.
    """
    graph = graph or _package_graph()
    fn = compute
    while isinstance(fn, functools.partial):
        fn = fn.func
    fn = getattr(fn, "__func__", fn)
    module = getattr(fn, "__module__", None)
    if module not in graph.files:
        raise ValueError(f"a cached stage's compute function ({fn!r}) is defined in {module!r}, outside "
                         f"{graph.root}: its code version cannot be derived")
    return (module,)


@functools.lru_cache(maxsize=None)
def _library_versions() -> str:
    out = []
    for lib in _LIBRARIES:
        try:
            out.append(f"{lib}={metadata.version(lib)}")
        except metadata.PackageNotFoundError:
            out.append(f"{lib}=none")
    return "".join(out)


def code_version(modules: Iterable[str] | None = None, graph: ImportGraph | None = None) -> str:
    """Hash of the source of ``modules`` and of every module they reach by imports (``None``:
    every module of the package), and of the numerical libraries' versions.

    Memoised per set of modules for the installed package; ``graph`` (a copy of the package,
    in tests) is computed afresh.
    """
    names = None if modules is None else frozenset([modules] if isinstance(modules, str) else modules)
    if graph is None and names in _code_versions:
        return _code_versions[names]
    g = graph or _package_graph()
    h = hashlib.sha256()
    for module in g.files if names is None else sorted(g.reachable(names)):
        h.update(g.files[module].relative_to(g.root).as_posix().encode() + b"\0")
        h.update(hashlib.sha256(g.source(module)).digest())
    h.update(_library_versions().encode())
    version = h.hexdigest()[:16]
    if graph is None:
        _code_versions[names] = version
    return version


def file_sha256(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
