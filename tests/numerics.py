"""How tests compare results across machines: decisions exactly, floats to a stated tolerance.

docs/determinism.md says which results are exact on any x86-64 machine and which are not;
the constants here are the tolerances it quotes.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

FLOAT_RTOL = 1e-9
"""Relative tolerance for a float computed from the data (metrics, EM trace, model parameters,
responsibilities, silhouettes). Other CPUs (BLAS kernels, SIMD paths) change them by about
1e-15 relative (measured under emulated CPUs: docs/determinism.md), EM's fixed point
contracts such differences instead of growing them, and a real change of the computation moves
them by far more than 1e-9."""
FLOAT_ATOL = 1e-300
"""Absolute tolerance beside :data:`FLOAT_RTOL`: below the smallest normal double (2.2e-308)
numbers are subnormal and carry only a few significant digits (Table II's probabilities reach
6e-320), so a last-bit change of their exponent moves them by more than any relative tolerance."""
SIMULATOR_RTOL = 0.05
"""Relative tolerance for what MuJoCo simulates (robot steps per episode): its contact numerics
differ by CPU (steps per episode 130.625 on an AMD EPYC against 130.5 here, one step of 1044);
5 % still catches a controller or task change, which moves them by tens of steps."""
SIMULATOR_FIELDS = frozenset({"steps", "steps_per_episode", "robot_steps_per_episode"})
"""Keys of results.json whose values MuJoCo's numerics decide (compared to :data:`SIMULATOR_RTOL`)."""


def _close(a: float, b: float, rtol: float) -> bool:
    return math.isclose(a, b, rel_tol=rtol, abs_tol=FLOAT_ATOL) or (math.isnan(a) and math.isnan(b))


def assert_same_values(got, want, path: str = "", *, approx_keys: frozenset[str] = frozenset()) -> None:
    """Nested JSON-like values equal: containers, strings, ints and bools exactly (decisions,
    counts, labels), floats to :data:`FLOAT_RTOL`, a number under a key in ``approx_keys`` to
    :data:`SIMULATOR_RTOL`. The first difference fails with its path."""
    if isinstance(want, dict):
        assert isinstance(got, dict), f"{path}: {type(got).__name__}, expected a mapping"
        assert sorted(got) == sorted(want), f"{path}: keys {sorted(set(got) ^ set(want))} differ"
        for key in want:
            assert_same_values(got[key], want[key], f"{path}/{key}", approx_keys=approx_keys)
        return
    if isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{path}: length {len(got)} != {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same_values(g, w, f"{path}[{i}]", approx_keys=approx_keys)
        return
    key = path.rsplit("/", 1)[-1]
    if key in approx_keys and isinstance(want, (int, float)) and not isinstance(want, bool):
        assert isinstance(got, (int, float)) and _close(float(got), float(want), SIMULATOR_RTOL), \
            f"{path}: {got!r} != {want!r} (simulator tolerance {SIMULATOR_RTOL})"
        return
    if isinstance(want, float) and not isinstance(got, bool) and isinstance(got, (int, float)):
        assert _close(float(got), want, FLOAT_RTOL), f"{path}: {got!r} != {want!r} (rtol {FLOAT_RTOL})"
        return
    assert type(got) is type(want) and got == want, f"{path}: {got!r} != {want!r}"


def assert_same_csv(got: Path, want: Path, name: str) -> None:
    """Two CSV files with the same columns and rows: text and integer columns exactly, float
    columns to :data:`FLOAT_RTOL`."""
    g, w = pd.read_csv(got), pd.read_csv(want)
    pd.testing.assert_frame_equal(g, w, check_exact=False, rtol=FLOAT_RTOL, atol=FLOAT_ATOL, obj=name)
    for column in w.columns:  # assert_frame_equal compares integer columns exactly only by default
        if not pd.api.types.is_float_dtype(w[column]):
            np.testing.assert_array_equal(g[column].to_numpy(), w[column].to_numpy(), err_msg=f"{name}: {column}")


def read_json(path: Path):
    return json.loads(Path(path).read_text())
