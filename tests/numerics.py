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
responsibilities, silhouettes). Other CPUs' BLAS kernels and SIMD paths change them by at most
8e-13 relative (the golden runs under three emulated CPUs, worst an EM-trace entry near 0;
docs/determinism.md), over 1000 times below this; a real change of the computation moves them
by far more."""
FLOAT_ATOL = 1e-12
"""Absolute tolerance beside :data:`FLOAT_RTOL`, for values near 0 where a relative one means
nothing: a difference of two O(1) numbers (paired silhouette differences, a residual) carries
an absolute error of about 1e-16, and probabilities below 2.2e-308 (Table II's reach 6e-320)
are subnormal with only a few significant digits. 1e-12 is 10^4 times that error and far below
any digit a report prints."""
SIMULATOR_RTOL = 0.05
"""Relative tolerance for what MuJoCo simulates (robot steps per episode): its contact numerics
differ by CPU (steps per episode 130.625 on an AMD EPYC against 130.5 here, one step of 1044);
5 % still catches a controller or task change, which moves them by tens of steps."""
SIMULATOR_FIELDS = frozenset({"steps", "steps_per_episode", "robot_steps_per_episode"})
"""Keys of results.json whose numbers MuJoCo's numerics decide (an episode's length), compared
to :data:`SIMULATOR_RTOL`; an episode's success is a decision and compares exactly."""
RENDERED_FIELDS = frozenset({"image_base64", "bytes", "frame_steps", "frame_seconds"})
"""Keys of results.json's filmstrips that hold the rendered frames (the steps they show, spread
over the simulated episode, and the renderer's pixels as JPEG): compared in presence only."""


def _close(a: float, b: float, rtol: float) -> bool:
    return math.isclose(a, b, rel_tol=rtol, abs_tol=FLOAT_ATOL) or (math.isnan(a) and math.isnan(b))


def assert_same_values(got, want, path: str = "", *, approx_keys: frozenset[str] = frozenset(),
                       _rtol: float = FLOAT_RTOL) -> None:
    """Nested JSON-like values equal: containers, strings, ints and bools exactly (decisions,
    counts, labels), floats to :data:`FLOAT_RTOL`; every number under a key in ``approx_keys``
    (ints too, in lists too) to :data:`SIMULATOR_RTOL`. The first difference fails with its path."""
    if isinstance(want, dict):
        assert isinstance(got, dict), f"{path}: {type(got).__name__}, expected a mapping"
        assert sorted(got) == sorted(want), f"{path}: keys {sorted(set(got) ^ set(want))} differ"
        for key in want:
            assert_same_values(got[key], want[key], f"{path}/{key}", approx_keys=approx_keys,
                               _rtol=SIMULATOR_RTOL if key in approx_keys else _rtol)
        return
    if isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{path}: length {len(got)} != {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_same_values(g, w, f"{path}[{i}]", approx_keys=approx_keys, _rtol=_rtol)
        return
    number = lambda v: isinstance(v, (int, float)) and not isinstance(v, bool)  # noqa: E731
    if number(want) and number(got) and (isinstance(want, float) or _rtol == SIMULATOR_RTOL):
        assert _close(float(got), float(want), _rtol), f"{path}: {got!r} != {want!r} (rtol {_rtol})"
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
