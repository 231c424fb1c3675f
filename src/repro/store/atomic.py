"""Atomic file writes: write to a temporary sibling, then rename onto the final name.

A reader (or a resumed sweep) therefore sees either the old file or the complete new one,
never a partial file under the final name; a crash leaves only a dot-prefixed ``.tmp-`` file,
which is removed when the write fails in-process.
"""
from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator

__all__ = ["atomic_path", "write_bytes_atomic", "write_text_atomic", "write_json_atomic"]


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` if the block succeeds."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(text: str, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_bytes_atomic(data: bytes, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_json_atomic(obj: Any, path: str | os.PathLike, *, indent: int = 2,
                      default: Callable[[Any], Any] | None = None) -> None:
    """JSON (NaN refused: a result is finite or null) written atomically."""
    write_text_atomic(json.dumps(obj, indent=indent, allow_nan=False, default=default) + "\n", path)
