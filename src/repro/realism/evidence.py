"""The evidence of "how real is the synthetic hand?": per-sequence realism statistics of three sets.

A run on realism-calibrated data (``data.realism_evidence=true``, set by
``conf/data/realistic.yaml``) and ``repro calibrate target=realism`` save this dict as
``realism.json``; the report's section reads it and never recomputes. The three sets:

* ``uncalibrated`` -- the generator's defaults (:class:`~repro.synth.generate.GeneratorConfig`),
* ``calibrated`` -- the generator the run used (the realism-calibrated preset),
* ``real`` -- the fetched fingerspelling lexicon (right hand, 2-D; ``make real-hands``), or
  ``None`` with the reason when it is not fetched.

Synthetic sets are the view-matched gestures (:data:`~repro.realism.distance.VIEW_MATCHED_GESTURES`)
on the :data:`~repro.realism.calibration.SEEDS_PER_CANDIDATE` seeds from :data:`EVIDENCE_SEED`
pooled, seeds of the search range (disjoint from the reported seeds 0-99 and from the search's
own seeds), so the distances are out-of-sample for the calibration too. They
are compared in image coordinates and re-timed like the real clips
(:func:`lexicon_time_factors`; :func:`repro.realism.distance.synthetic_statistics`).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from repro.data.lexicon import INTERPOLATION_RULE, lexicon_dir
from repro.data.pose import read_pose
from repro.realism.statistics import STATISTICS, summary
from repro.realism.calibration import SEARCH_SEED, SEEDS_PER_CANDIDATE
from repro.realism.distance import (
    MATCHED, VIEW_MATCHED_GESTURES, distance_rows, nearer, objective, pooled_statistics, real_statistics,
)
from repro.synth.generate import GeneratorConfig

__all__ = [
    "EVIDENCE_SEED", "SETS", "TRIM_KEPT", "json_ready", "lexicon_time_factors", "real_lexicon_statistics",
    "realism_evidence",
]

EVIDENCE_SEED = SEARCH_SEED + 10
"""First seed of the synthetic sets of the evidence (the search uses 100000-100003 and checks on
100004-100007)."""
SETS: tuple[str, ...] = ("uncalibrated", "calibrated", "real")
"""The compared sets, in the order the report shows them."""


TRIM_KEPT = 0.65
"""Share of a recording's frames that ``trim_pose`` keeps, on average: the wheel's
``preprocess_files.py`` states "trim pose (35% saving)" of the files, whose size is proportional
to their frames. The language's speed-up factor is its mean *trimmed* duration, which the wheel
does not hold; :func:`lexicon_time_factors` estimates it from the recorded durations with this."""


def lexicon_time_factors(data, root: str | os.PathLike) -> dict[str, float]:
    """Per language, the estimated factor by which the preprocessing sped its clips up.

    The script re-times each clip to ``fps / D`` frames per second, ``D`` the language's mean
    duration (s) after trimming. Estimated as ``TRIM_KEPT * mean recorded duration
    (data.csv: end - start) / mean processed duration (n_frames / fps)``, at least 1.
    Languages whose clips are not in ``data.csv`` are left out.
    """
    import pandas as pd

    table = pd.read_csv(Path(root) / "data.csv", usecols=["path", "start", "end"])
    m = data.meta[["path", "language", "n_frames", "fps"]].merge(table, on="path", how="inner")
    m = m.assign(recorded=(m["end"] - m["start"]) / 1000.0, processed=m["n_frames"] / m["fps"])
    g = m.groupby("language")[["recorded", "processed"]].mean()
    factor = (TRIM_KEPT * g["recorded"] / g["processed"]).clip(lower=1.0)
    return {str(k): float(round(v, 4)) for k, v in factor.sort_index().items()}


def real_lexicon_statistics(path: str | os.PathLike | None = None, *, hand: str = "right") -> tuple[
        dict[str, np.ndarray] | None, dict[str, Any]]:
    """Realism statistics of the fetched lexicon, or ``None`` and why not.

    Returns the statistics and a description (``path``, ``clips``, ``languages``,
    ``noise_certified``, ``time_factors`` per language, and ``missing`` when not fetched).
    """
    root = Path(path) if path is not None else lexicon_dir()
    if not (root / "index.csv").exists():
        return None, {"path": str(root), "missing": f"real hands not fetched ({root}/index.csv absent): run `make real-hands`"}
    data = read_pose(root, hand=hand, skip_missing_hand=True)
    stats, certified = real_statistics(data)
    info = {"path": str(root), "hand": hand, "clips": data.n_videos,
            "frames": int(data.meta["n_frames"].sum()), "languages": int(data.meta["language"].nunique()),
            "noise_certified": certified,
            "time_factors": lexicon_time_factors(data, root) if (root / "data.csv").exists() else {}}
    if not certified:
        info["note"] = f"noise statistics use every clip ({INTERPOLATION_RULE})"
    return stats, info


def json_ready(obj: Any) -> Any:
    """NaN -> None throughout (a run's JSON files hold finite numbers or null)."""
    if isinstance(obj, Mapping):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _values(stats: Mapping[str, np.ndarray]) -> dict[str, list[float | None]]:
    return {name: [None if not np.isfinite(v) else float(v) for v in np.asarray(stats[name], dtype=float)]
            for name in STATISTICS}


def realism_evidence(calibrated: GeneratorConfig, *, real: Mapping[str, np.ndarray] | None,
                     real_info: Mapping[str, Any], seed: int = EVIDENCE_SEED,
                     videos_per_gesture: int = 20, time_factors=None) -> dict[str, Any]:
    """Per-sequence statistics of the three :data:`SETS`, their summaries and distances to real.

    Parameters
    ----------
    calibrated : GeneratorConfig
        The realism-calibrated generator (the run's ``data.synth``).
    real : mapping of str -> ndarray of shape (n_real,), or None
        :func:`real_lexicon_statistics`' statistics (None: not fetched).
    real_info : mapping
        Its description (kept in the evidence).
    seed : int
        Seed of both synthetic sets (>= :data:`~repro.realism.calibration.SEARCH_SEED`).
    videos_per_gesture : int
    time_factors : sequence of float, optional
        The real clips' re-timing factors (default: ``real_info["time_factors"]``' values);
        both synthetic sets are re-timed by them.

    Returns
    -------
    dict
        ``statistics``, ``matched``, ``gestures``, ``seed``, ``real`` (``real_info``),
        ``values`` (set -> statistic -> list, None for undefined), ``summary`` (set ->
        statistic -> median/q10/q90/n), ``distances`` (synthetic set -> statistic ->
        wasserstein/ks/n and ``distance``, the one compared; empty without real data), ``objective`` (synthetic set -> the
        calibration's objective; empty without real data), ``closer`` (statistic -> whether the
        calibrated set is nearer the real one than the uncalibrated), ``space``,
        ``time_factors``. JSON-ready.
    """
    if time_factors is None:
        time_factors = list((real_info.get("time_factors") or {}).values()) or None
    seeds = list(range(seed, seed + SEEDS_PER_CANDIDATE))
    kw = dict(seeds=seeds, videos_per_gesture=videos_per_gesture, time_factors=time_factors)
    sets = {
        "uncalibrated": pooled_statistics(GeneratorConfig(), **kw),
        "calibrated": pooled_statistics(calibrated, **kw),
    }
    if real is not None:
        sets["real"] = dict(real)
    distances, objectives, closer = {}, {}, {}
    if real is not None:
        for name in ("uncalibrated", "calibrated"):
            distances[name] = distance_rows(sets[name], real)
            objectives[name] = objective(real, sets[name])
        for stat in STATISTICS:
            closer[stat] = nearer(distances["calibrated"][stat]["distance"],
                                  distances["uncalibrated"][stat]["distance"])
    return json_ready({
        "statistics": list(STATISTICS), "matched": list(MATCHED), "gestures": list(VIEW_MATCHED_GESTURES),
        "seed": seed, "seeds": seeds, "videos_per_gesture": videos_per_gesture, "real": dict(real_info),
        "values": {name: _values(s) for name, s in sets.items()},
        "summary": {name: summary(s) for name, s in sets.items()},
        "distances": distances, "objective": objectives, "closer": closer,
        "space": "image coordinates (synthetic: focal_px * (x/z, y/z))",
        "time_factors": list(time_factors) if time_factors else None,
    })
