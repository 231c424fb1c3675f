"""One stage-cache entry on disk: :class:`CacheEntry` (arrays, frames, a JSON document) and its
files -- ``*.npy`` read without pickle into the buffer that was checked, ``*.parquet``,
``data.json`` and ``manifest.json`` (the size and sha256 of every file, written last)."""
from __future__ import annotations

import hashlib
import io
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from repro.store.cache_keys import file_sha256

__all__ = ["CacheEntry", "ENTRY_FILE", "read_entry", "write_entry_files"]


ENTRY_FILE = re.compile(r"[\w.-]+\.(?:npy|parquet)|data\.json|manifest\.json")
"""Names of the files an entry directory holds (:func:`write_entry_files`, and the manifest)."""


@dataclass
class CacheEntry:
    """What a stage stored: arrays, data frames and a JSON document."""

    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    frames: dict[str, Any] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict)


def _read_exact(path: Path, size: int) -> np.ndarray:
    """The file's bytes as a uint8 array; ValueError unless it has exactly ``size`` bytes.

    ``np.empty`` + ``readinto``: one pass over the data, no zero-filling, no second copy."""
    buf = np.empty(size, dtype=np.uint8)
    with open(path, "rb") as fh:
        n = fh.readinto(memoryview(buf))
        extra = fh.read(1)
    if n != size or extra:
        raise ValueError(f"{path.name} is not {size} bytes long (truncated or overwritten)")
    return buf


def _npy_from_buffer(buf: np.ndarray) -> np.ndarray:
    """A writable array over the bytes of a .npy file (no pickle, no copy)."""
    stream = io.BytesIO(buf[: 1 << 16].tobytes())  # the header is at most 64 KiB
    major, _ = np.lib.format.read_magic(stream)
    read_header = {1: np.lib.format.read_array_header_1_0, 2: np.lib.format.read_array_header_2_0}.get(major)
    if read_header is None:
        raise ValueError(f".npy format version {major} is not supported")
    shape, fortran, dtype = read_header(stream)
    if dtype.hasobject:
        raise ValueError("object arrays are not allowed (they need pickle)")
    count = int(np.prod(shape)) if shape else 1
    arr = buf[stream.tell(): stream.tell() + count * dtype.itemsize].view(dtype)
    return arr.reshape(shape, order="F" if fortran else "C")


def read_entry(path: Path, *, verify: bool) -> CacheEntry:
    """The entry in directory ``path``; ValueError (or OSError) for any defect.

    Parameters
    ----------
    path : Path
        An entry directory holding ``manifest.json``.
    verify : bool
        Check each file's sha256 against the manifest (its size is always checked).
    """
    manifest = json.loads((path / "manifest.json").read_text())
    files = manifest["files"]
    entry = CacheEntry()
    for name, info in files.items():
        # Each file is read once, into a buffer that becomes the array: the bytes that are
        # checked are the bytes that are used, and a 22 MB dataset is not copied again.
        raw = _read_exact(path / name, info["bytes"])
        if verify and hashlib.sha256(raw).hexdigest() != info["sha256"]:
            raise ValueError(f"{name} does not match its sha256")
        stem, suffix = name.rsplit(".", 1)
        if suffix == "npy":
            entry.arrays[stem] = _npy_from_buffer(raw)
        elif suffix == "parquet":  # page checksums verified too (with verify=False, the only check)
            from repro.store.table_files import read_parquet

            entry.frames[stem] = read_parquet(raw.tobytes(), name=path / name)
        elif name == "data.json":
            entry.data = json.loads(raw.tobytes())
    return entry


class _Stream:
    """A file seen by :func:`numpy.save` through its ``write`` only. numpy writes a real file
    with C ``fwrite``, whose short write on a full disk becomes an OSError without errno
    ("264600 requested and 32752 written"); through ``write`` it is ENOSPC, as for any write."""

    def __init__(self, fh: Any):
        self.write = fh.write


def write_entry_files(directory: Path, entry: CacheEntry) -> dict[str, dict[str, Any]]:
    """Write ``entry``'s files into ``directory``; their sizes and sha256 by file name (the
    manifest's ``files``). TypeError for an object array (it would need pickle)."""
    files: dict[str, dict[str, Any]] = {}
    for name, arr in entry.arrays.items():
        arr = np.asarray(arr)
        if arr.dtype == object:
            raise TypeError(f"cache: array '{name}' has dtype object (would need pickle)")
        with open(directory / f"{name}.npy", "wb") as fh:
            np.save(_Stream(fh), arr, allow_pickle=False)
        files[f"{name}.npy"] = {}
    from repro.store.table_files import write_parquet

    for name, frame in entry.frames.items():
        write_parquet(frame, directory / f"{name}.parquet")
        files[f"{name}.parquet"] = {}
    (directory / "data.json").write_text(json.dumps(entry.data, allow_nan=False))
    files["data.json"] = {}
    for name in files:
        f = directory / name
        files[name] = {"bytes": f.stat().st_size, "sha256": file_sha256(f)}
    return files
