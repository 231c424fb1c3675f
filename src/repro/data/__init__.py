"""The landmark data boundary: vocabulary, the landmark table format and splits.

The vocabulary (:mod:`repro.data.schema`) is imported here; the table code, which needs pandas,
only when one of its names is asked for, so the config schema loads no pandas.
"""
from repro.data.schema import (
    DEFAULT_GESTURES,
    LANDMARK_NAMES,
    N_LANDMARKS,
    TABLE_COLUMNS,
)

__all__ = [
    "DEFAULT_GESTURES",
    "LANDMARK_NAMES",
    "N_LANDMARKS",
    "TABLE_COLUMNS",
    "LandmarkSet",
    "read_table",
    "write_table",
]


def __getattr__(name: str):
    if name in ("LandmarkSet", "read_table", "write_table"):
        from repro.data import table

        return getattr(table, name)
    raise AttributeError(f"module 'repro.data' has no attribute {name!r}")
