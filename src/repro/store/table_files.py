"""How the project's tables go to and come from files: CSV safe to open in a spreadsheet, and
Parquet whose pages carry checksums.

**CSV.** A text cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return is a
formula to a spreadsheet (an id like ``=HYPERLINK(...)`` would run when a reviewer opens
features.csv). Following OWASP's rule, every CSV the project writes goes through
:func:`csv_text`, which prefixes such cells with a single quote. Only text cells are escaped
(a float column's ``-0.5`` stays a number), and text that is a plain decimal number (``-1``,
``-0.5e3``) is left as it is: a spreadsheet reads it as the number it is, not as a formula.
The escape is undone by :func:`unescape_frame` wherever the project reads its own CSV back
(landmark tables, the report, a sweep's aggregate), so ids read back as written: a cell that
itself begins with a quote followed by one of those characters (or by another quote) gets a
quote too, so that every text value survives the round trip.

**Parquet.** A Parquet file with bytes written over in the middle of a page reads without error
(the values just change). :func:`write_parquet` writes a CRC checksum with every page and
:func:`read_parquet` verifies them, so such a file is refused. A file written elsewhere without
checksums has nothing to verify and is read as before.
"""
from __future__ import annotations

import io
import os
import re
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from repro.errors import DataError

__all__ = ["FORMULA_START", "csv_text", "escape_cell", "unescape_cell", "escape_frame", "unescape_frame",
           "PARQUET_WRITE_OPTIONS", "PARQUET_READ_OPTIONS", "write_parquet", "read_parquet"]

FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
"""First characters that make a spreadsheet read a cell as a formula (OWASP, CSV injection)."""
_QUOTE = "'"
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def escape_cell(value: str) -> str:
    """``value`` as it is written to a CSV cell: with a leading ``'`` if a spreadsheet would read
    it as a formula, or if it already begins with ``'`` followed by a character that
    :func:`unescape_cell` would take for an escape."""
    if not value:
        return value
    first = value[0]
    if first in FORMULA_START and not _NUMBER.fullmatch(value):
        return _QUOTE + value
    if first == _QUOTE and value[1:2] and (value[1] in FORMULA_START or value[1] == _QUOTE):
        return _QUOTE + value
    return value


def unescape_cell(value: str) -> str:
    """The inverse of :func:`escape_cell`: ``unescape_cell(escape_cell(s)) == s`` for every text."""
    if value[:1] == _QUOTE and value[1:2] and (value[1] in FORMULA_START or value[1] == _QUOTE):
        return value[1:]
    return value


def _text_columns(frame: pd.DataFrame, columns: Iterable[str] | None) -> list[str]:
    names = list(frame.columns) if columns is None else [c for c in columns if c in frame.columns]
    return [c for c in names if frame[c].dtype.kind == "O" or pd.api.types.is_string_dtype(frame[c].dtype)]


def _map_column(frame: pd.DataFrame, column: str, fn) -> tuple[pd.Series | None, bool]:
    """The column with ``fn`` applied to its text values (None if ``fn`` changes none of them),
    and whether any of them holds a carriage return; worked out on the distinct values (a
    landmark table repeats each id thousands of times)."""
    values = frame[column]
    changed = {}
    has_cr = False
    for u in pd.unique(values.to_numpy()):
        if isinstance(u, str):
            has_cr = has_cr or "\r" in u
            new = fn(u)
            if new != u:
                changed[u] = new
    if not changed:
        return None, has_cr
    return values.map(lambda v: changed.get(v, v) if isinstance(v, str) else v).astype(values.dtype), has_cr


def _escaped(frame: pd.DataFrame) -> tuple[pd.DataFrame, bool]:
    out, has_cr = frame, False
    for column in _text_columns(frame, None):
        mapped, cr = _map_column(frame, column, escape_cell)
        has_cr = has_cr or cr
        if mapped is not None:
            out = out.copy() if out is frame else out
            out[column] = mapped
    return out, has_cr


def escape_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with every text cell passed through :func:`escape_cell` (a copy if anything changed)."""
    return _escaped(frame)[0]


def unescape_frame(frame: pd.DataFrame, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """``frame`` read from one of the project's CSV files with its text cells (of ``columns``, or
    all) passed through :func:`unescape_cell`, in place; returns ``frame``."""
    for column in _text_columns(frame, columns):
        mapped, _ = _map_column(frame, column, unescape_cell)
        if mapped is not None:
            frame[column] = mapped
    return frame


def csv_text(frame: pd.DataFrame, **to_csv: Any) -> str:
    """The text of ``frame`` as one of the project's CSV files: no index, ``\\n`` line ends,
    text cells escaped against formula injection (:func:`escape_cell`). ``to_csv`` is passed on
    to :meth:`pandas.DataFrame.to_csv` (e.g. ``float_format``, ``na_rep``)."""
    options = {"index": False, "lineterminator": "\n", **to_csv}
    escaped, has_cr = _escaped(frame)
    if has_cr and options["lineterminator"] == "\n":
        # Python's csv writer quotes only the line terminator's characters: a bare CR in a cell
        # would end the row for every reader. With CRLF line ends such cells are quoted.
        options["lineterminator"] = "\r\n"
    return escaped.to_csv(**options)


PARQUET_WRITE_OPTIONS = {"write_page_checksum": True}
"""pyarrow writer options of every Parquet file the project writes."""
PARQUET_READ_OPTIONS = {"page_checksum_verification": True}
"""pyarrow reader options of every Parquet file the project reads."""


def write_parquet(frame: pd.DataFrame, target: str | os.PathLike | io.IOBase) -> None:
    """``frame`` (without its index) as Parquet with page checksums."""
    frame.to_parquet(target, index=False, **PARQUET_WRITE_OPTIONS)


def read_parquet(source: str | os.PathLike | bytes, *, name: str | os.PathLike | None = None) -> pd.DataFrame:
    """The frame in a Parquet file (a path, or its bytes), its page checksums verified.

    Raises
    ------
    DataError
        Naming ``name`` (default: the path) when the file is not readable Parquet or a page
        does not match its checksum (bytes changed since it was written).
    """
    where = str(name if name is not None else source if not isinstance(source, bytes) else "<parquet bytes>")
    target = io.BytesIO(source) if isinstance(source, bytes) else Path(source)
    try:
        return pd.read_parquet(target, **PARQUET_READ_OPTIONS)
    except Exception as exc:  # pyarrow raises OSError, ArrowInvalid, ... for a bad file
        if "checksum" in str(exc).lower():
            raise DataError("is corrupt: a page does not match the checksum it was written with "
                            f"(its bytes changed since it was written; {exc}); expected the file as written",
                            source=where) from exc
        raise DataError(f"not a readable Parquet file ({exc})", source=where) from exc
