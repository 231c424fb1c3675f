"""The stage cache's upkeep: what is in it, and clearing and pruning it (:class:`CacheUpkeep`,
the part of :class:`repro.store.cache.StageCache` behind ``repro cache info | clear | prune``).

What belongs to the cache is decided per entry, never per folder name: an entry is a directory
``<stage>/<key[:2]>/<key>`` (``key`` 64 hex digits) whose ``manifest.json`` names that stage and
key; a temporary directory is ``<stage>/<key[:2]>/.tmp-<pid>-<hex8>`` (or ``.trash-``). ``clear``
deletes only those, so ``--dir`` pointed at a project root (which holds ``data/``, ``outputs/``)
removes nothing else, and lists what it kept.

Last use: an entry directory's modification time is the time it was stored or last hit
(:meth:`repro.store.cache.StageCache.load` touches it); ``prune`` removes least recently used entries first.
"""
from __future__ import annotations

import json
import logging
import os
import re
import shutil
from pathlib import Path
from typing import Any, Iterable

from repro.store.cache_entry import ENTRY_FILE
from repro.store.cache_keys import STAGES

__all__ = ["CacheUpkeep", "WARN_BYTES", "parse_size"]

log = logging.getLogger("repro.store.cache")

_KEY = re.compile(r"[0-9a-f]{64}")
_SHARD = re.compile(r"[0-9a-f]{2}")
_TEMP = re.compile(r"\.(?:tmp|trash)-(\d+)-[0-9a-f]{8}")
_LIST_KEPT = 10  # how many kept paths `clear` names

WARN_BYTES = 5 * 10**9
"""Above this size (5 GB) a run warns once that ``repro cache prune`` can shrink the cache."""
_SIZE = re.compile(r"\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(i?)b?\s*", re.IGNORECASE)


def parse_size(text: str) -> int:
    """``"2G"`` -> 2_000_000_000 bytes: K, M, G, T are powers of 1000, Ki, Mi, Gi, Ti of 1024
    (a trailing B is allowed); ValueError for anything else."""
    m = _SIZE.fullmatch(text or "")
    if m is None:
        raise ValueError(f"'{text}' is not a size; expected a number with an optional K, M, G or T (e.g. 2G, 500M)")
    power = "kmgt".find(m.group(2).lower()) + 1 if m.group(2) else 0
    return int(float(m.group(1)) * (1024 if m.group(3) else 1000) ** power)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class CacheUpkeep:
    """Inspection and upkeep of a stage cache's directory (``root``); mixed into
    :class:`repro.store.cache.StageCache`, which provides ``root``, ``path`` and ``_remove``."""

    root: Path

    # ------------------------------------------------------------------ inspect

    def info(self) -> dict[str, Any]:
        """Entries and bytes per stage, plus leftovers of killed writers."""
        out: dict[str, Any] = {"root": str(self.root), "stages": {}, "stale_temp": 0}
        for stage in STAGES:
            d = self.root / stage
            n = size = 0
            for entry in self._children(stage):
                if self._is_temp(entry):
                    out["stale_temp"] += 1
                elif self._is_entry(stage, entry):
                    n += 1
                    size += sum(f.stat().st_size for f in entry.iterdir() if f.is_file())
            out["stages"][stage] = {"entries": n, "bytes": size}
        out["bytes"] = sum(s["bytes"] for s in out["stages"].values())
        out["entries"] = sum(s["entries"] for s in out["stages"].values())
        return out

    def _children(self, stage: str) -> Iterable[Path]:
        """The directories at entry depth of a stage, ``<stage>/<xx>/*`` (no symlinks followed)."""
        d = self.root / stage
        if not d.is_dir() or d.is_symlink():
            return []
        return [e for shard in sorted(d.iterdir()) if self._is_shard(shard) for e in sorted(shard.iterdir())]

    @staticmethod
    def _is_shard(path: Path) -> bool:
        return path.is_dir() and not path.is_symlink() and _SHARD.fullmatch(path.name) is not None

    @staticmethod
    def _is_temp(path: Path) -> bool:
        """A temporary directory of :meth:`store` or :meth:`_remove` (its name says whose pid)
        holding nothing but files an entry has: a directory that only looks like one is kept."""
        if not path.is_dir() or path.is_symlink() or _TEMP.fullmatch(path.name) is None:
            return False
        try:
            return all(ENTRY_FILE.fullmatch(p.name) and p.is_file() and not p.is_symlink() for p in path.iterdir())
        except OSError:
            return False

    @staticmethod
    def _is_entry(stage: str, path: Path) -> bool:
        """True if ``path`` is an entry this cache wrote: ``<stage>/<key[:2]>/<key>`` whose
        manifest names the same stage and key (the check made before anything is deleted)."""
        key = path.name
        if _KEY.fullmatch(key) is None or path.parent.name != key[:2] or path.is_symlink() or not path.is_dir():
            return False
        try:
            manifest = json.loads((path / "manifest.json").read_text())
        except (OSError, ValueError):
            return False
        return isinstance(manifest, dict) and manifest.get("stage") == stage and manifest.get("key") == key

    def foreign(self, stage: str | None = None) -> list[Path]:
        """Paths under the cache root that the cache did not create (what ``clear`` leaves alone).

        Listed at the shallowest level at which they differ from the cache's layout: a root item
        that is not a stage directory, a non-shard item in a stage directory, a non-entry in a shard.
        """
        stages = [stage] if stage else list(STAGES)
        out: list[Path] = []
        if not self.root.is_dir():
            return out
        if stage is None:
            out += [p for p in sorted(self.root.iterdir()) if p.name not in STAGES]
        for s in stages:
            d = self.root / s
            if not d.exists() and not d.is_symlink():
                continue
            if d.is_symlink() or not d.is_dir():
                out.append(d)
                continue
            for shard in sorted(d.iterdir()):
                if not self._is_shard(shard):
                    out.append(shard)
                    continue
                out += [e for e in sorted(shard.iterdir()) if not (self._is_entry(s, e) or self._is_temp(e))]
        return out

    def clean_stale(self) -> int:
        """Remove temporary directories left by writers that died (their pid is gone)."""
        removed = 0
        for stage in STAGES:
            touched = set()
            for tmp in self._children(stage):
                if self._is_temp(tmp) and not _pid_alive(int(_TEMP.fullmatch(tmp.name).group(1))):
                    shutil.rmtree(tmp, ignore_errors=True)
                    removed += 1
                    touched.add(tmp.parent)
            self._prune_empty(stage, touched)
        return removed

    def clear(self, stage: str | None = None) -> int:
        """Delete every entry (of one stage); returns the number of entries removed.

        Only entries that pass :meth:`_is_entry` are deleted, each by rename-then-remove; shard
        and stage directories go only when they are left empty. Everything else under the root
        stays where it is and is named in a warning (see :meth:`foreign`).
        """
        stages = [stage] if stage else list(STAGES)
        for s in stages:
            if s not in STAGES:
                raise ValueError(f"unknown stage '{s}'; known: {sorted(STAGES)}")
        removed = 0
        for s in stages:
            touched = set()
            for entry in self._children(s):
                if self._is_entry(s, entry):
                    self._remove(entry)
                    removed += 1
                    touched.add(entry.parent)
            self._prune_empty(s, touched)
        kept = self.foreign(stage)
        if kept:
            names = ", ".join(str(p.relative_to(self.root)) for p in kept[:_LIST_KEPT])
            more = f" and {len(kept) - _LIST_KEPT} more" if len(kept) > _LIST_KEPT else ""
            log.warning("cache clear: kept %d item(s) in %s that the cache did not create: %s%s",
                        len(kept), self.root, names, more)
        return removed

    def entries(self) -> list[dict[str, Any]]:
        """Every entry the cache wrote (:meth:`_is_entry`): stage, path, bytes, last use (mtime)."""
        out = []
        for stage in STAGES:
            for entry in self._children(stage):
                if self._is_entry(stage, entry):
                    try:
                        size = sum(f.stat().st_size for f in entry.iterdir() if f.is_file())
                        used = entry.stat().st_mtime
                    except OSError:  # removed by another process meanwhile
                        continue
                    out.append({"stage": stage, "path": entry, "bytes": size, "used": used})
        return out

    def prune(self, max_bytes: int) -> dict[str, int]:
        """Remove least recently used entries (last hit or store time; ties: older path order)
        until the entries total at most ``max_bytes``. Only entries that pass :meth:`_is_entry`
        are counted and removed, as by :meth:`clear`. Returns entries/bytes removed and kept."""
        found = sorted(self.entries(), key=lambda e: (e["used"], e["stage"], e["path"].name))
        total = sum(e["bytes"] for e in found)
        removed = freed = 0
        touched: dict[str, set[Path]] = {}
        for e in found:
            if total - freed <= max_bytes:
                break
            self._remove(e["path"])
            removed += 1
            freed += e["bytes"]
            touched.setdefault(e["stage"], set()).add(e["path"].parent)
        for stage, shards in touched.items():
            self._prune_empty(stage, shards)
        return {"removed": removed, "freed_bytes": freed, "kept": len(found) - removed, "kept_bytes": total - freed}

    def size_warning(self, limit: int | None = None) -> str | None:
        """One line when the entries exceed ``limit`` bytes (default :data:`WARN_BYTES`), else None."""
        limit = WARN_BYTES if limit is None else limit
        if not self.enabled or not self.root.is_dir():
            return None
        size = sum(e["bytes"] for e in self.entries())
        if size <= limit:
            return None
        return (f"the stage cache {self.root} holds {size / 1e9:.1f} GB (more than {limit / 1e9:g} GB); "
                f"`repro cache prune --max-size 2G` removes the least recently used entries")

    def _prune_empty(self, stage: str, touched: set[Path]) -> None:
        """Remove empty shard directories of ``stage`` and then the stage directory, if that left
        it empty -- but the stage directory only when this call emptied something in it
        (``touched``: the shards entries were just deleted from): an empty ``data/`` of a project
        root that ``--dir`` points at is not the cache's to remove. rmdir removes only empty
        directories: one holding anything else survives."""
        d = self.root / stage
        if not d.is_dir() or d.is_symlink():
            return
        for shard in d.iterdir():
            if self._is_shard(shard):
                try:
                    shard.rmdir()
                    touched.add(shard)
                except OSError:
                    pass
        if touched:
            try:
                d.rmdir()
            except OSError:
                pass
