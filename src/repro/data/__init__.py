"""The landmark data boundary: vocabulary, the landmark table format and splits."""
from repro.data.schema import (
    DEFAULT_GESTURES,
    LANDMARK_NAMES,
    N_LANDMARKS,
    TABLE_COLUMNS,
)
from repro.data.table import LandmarkSet, read_table, write_table

__all__ = [
    "DEFAULT_GESTURES",
    "LANDMARK_NAMES",
    "N_LANDMARKS",
    "TABLE_COLUMNS",
    "LandmarkSet",
    "read_table",
    "write_table",
]
