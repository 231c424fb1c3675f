"""Tune the generator so that its hands *look* real: realism statistics, never the claim.

A pure function of the real statistics (:func:`repro.realism.statistics.statistics_of` of real clips) and
a base :class:`~repro.synth.generate.GeneratorConfig`: a seeded space-filling design
(``scipy.stats.qmc.LatinHypercube``) over the knobs that the scale-free 2-D statistics can see,
refined in rounds around the best point, minimising the sum over :data:`MATCHED` of each
statistic's distance to the real hands (:func:`distance_to_real`: the Wasserstein distance
between synthetic and real per-clip values; for the missing rate the difference of the rates
within clips that show the hand, :func:`repro.realism.statistics.missing_rate`), each divided by the real
10-90 % spread (so that no statistic's unit dominates; both in :mod:`repro.realism.distance`). It
never computes a silhouette, a feature or an accuracy. The preset it writes is
:func:`repro.realism.preset.preset_text`.

**Enough clips per candidate.** A candidate is judged on :data:`SEEDS_PER_CANDIDATE` seeds
pooled (160 clips of the two view-matched gestures, 8 anatomy groups), the same seeds for every
candidate (common random numbers), and checked on as many fresh seeds: on one seed (40 clips)
the jitter's distance moved by 0.05-0.15 from seed to seed and the missing rate's order against
the default flipped.

Knobs (:class:`RealismKnobs`, searched within :data:`KNOB_RANGES`):

* ``xy_noise_px``, ``detector_jitter_m`` -- the detector's white noise, in the image plane and
  in 3-D (``sensor.``; the 3-D jitter's x-y part is image-plane noise too, so the white noise
  can only fall below the default's with it);
* ``ar_noise_px``, ``ar_coef`` -- the tracker's correlated image-plane error (``sensor.``),
  which lets bone CV, jitter and bone-length autocorrelation be matched together;
* ``frame_dropout``, ``landmark_dropout``, ``edge_dropout`` -- the sensor's missing-frame /
  missing-point rates, and the hand missing at a clip's ends (where every real missing frame
  is: interpolation filled the interior gaps);
* ``rest_curl`` -- centre of the per-person resting finger curl (width kept: finger spread);
* ``finger_bone_spread``, ``palm_bone_spread`` -- per-person anatomy (``persons.``), seen by
  the ratio spreads across persons.

The depth noise stays at the RealSense-class default (the real z is flat, nothing here
measures it); the hand size is invisible to scale-free statistics; the
wrist's travel (the motion programs: 5 s gestures against ~1 s letters) and the dropout run
lengths are reported, not matched.

Seeds: candidates are generated from ``seed .. seed + k - 1`` (default :data:`SEARCH_SEED` =
100000, ``k`` = :data:`SEEDS_PER_CANDIDATE`) and checked on ``seed + k .. seed + 2k - 1``; the
reported runs use seeds 0-99, so the search never sees their data.
"""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from repro.config.commands import SEARCH_SEED, SEEDS_PER_CANDIDATE  # the calibrate schema's defaults
from repro.errors import ConfigError
from repro.realism.distance import (
    MATCHED, VIEW_MATCHED_GESTURES, distance_rows, distance_to_real, nearer, objective, pooled_statistics, real_spreads,
)
from repro.realism.statistics import STATISTICS, summary
from repro.synth.generate import GeneratorConfig

__all__ = [
    "UNMATCHABLE", "SEARCH_SEED", "SEEDS_PER_CANDIDATE", "KNOB_RANGES", "SENSOR_KNOBS", "PERSON_KNOBS",
    "RealismKnobs", "RealismCalibration", "apply_knobs", "apply_overrides", "calibrate_realism",
]

UNMATCHABLE: dict[str, str] = {
    "wrist_travel": "motion, not sensor or anatomy: the four gestures' 5 s programs against ~1 s letters; no knob "
                    "of the search moves it",
    "dropout_run": "re-timing fills interior gaps and shortens the edge runs; defined on few clips (45 real ones)",
}
"""Why each reported statistic is not matched."""
_LIMITS: dict[str, str] = {
    "jitter": "at the lexicon's rate the gestures' own motion sets the upper quarter of the synthetic clips' "
              "jitter (0.34-0.83 hand sizes against the real q75-q95 0.19-0.41), which no noise knob moves; "
              "the noise moves only the lower half, and a real median with little white noise costs an "
              "autocorrelation about twice the real one",
    "dropout_rate": "re-timing fills interior gaps on both sides, so only missing clip ends count (edge_dropout); "
                    "the real missing rate is 0.0066, carried by 45 of 559 clips",
}
"""What limits a matched statistic when the calibration could not bring it nearer than the default."""
KNOB_RANGES: dict[str, tuple[float, float]] = {
    "xy_noise_px": (0.0, 6.0),
    "detector_jitter_m": (0.0, 0.003),
    "ar_noise_px": (0.0, 12.0),
    "ar_coef": (0.0, 0.95),
    "frame_dropout": (0.0, 0.02),
    "landmark_dropout": (0.0, 0.005),
    "edge_dropout": (0.0, 0.3),
    "rest_curl": (0.1, 0.5),  # the centre; >= 0.1 keeps the default width (0.2) inside [0, 1]
    "finger_bone_spread": (0.0, 0.3),
    "palm_bone_spread": (0.0, 0.15),
}
"""The box the design searches, per knob (the one place these bounds live)."""


@dataclass(frozen=True)
class RealismKnobs:
    """The generator settings the search moves (see module docstring)."""

    xy_noise_px: float
    detector_jitter_m: float
    ar_noise_px: float
    ar_coef: float
    frame_dropout: float
    landmark_dropout: float
    edge_dropout: float
    rest_curl: float
    finger_bone_spread: float
    palm_bone_spread: float

    @classmethod
    def of(cls, cfg: GeneratorConfig) -> "RealismKnobs":
        rc, s, p = cfg.persons.rest_curl, cfg.sensor, cfg.persons
        return cls(s.xy_noise_px, s.detector_jitter_m, s.ar_noise_px, s.ar_coef, s.frame_dropout, s.landmark_dropout,
                   s.edge_dropout, 0.5 * (rc.low + rc.high), p.finger_bone_spread, p.palm_bone_spread)

    def as_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in dataclasses.fields(self)}


SENSOR_KNOBS = ("xy_noise_px", "detector_jitter_m", "ar_noise_px", "ar_coef", "frame_dropout", "landmark_dropout",
                 "edge_dropout")
"""The knobs that are ``synth.sensor`` fields."""
PERSON_KNOBS = ("finger_bone_spread", "palm_bone_spread")
"""The knobs that are ``synth.persons`` fields (``rest_curl``, a range, is set apart)."""


def apply_knobs(base: GeneratorConfig, knobs: RealismKnobs) -> GeneratorConfig:
    """A copy of ``base`` with ``knobs`` set (``rest_curl``: the range moved to the new centre,
    width kept, clipped to [0, 1])."""
    cfg = copy.deepcopy(base)
    for name in SENSOR_KNOBS:
        setattr(cfg.sensor, name, float(getattr(knobs, name)))
    for name in PERSON_KNOBS:
        setattr(cfg.persons, name, float(getattr(knobs, name)))
    rc = cfg.persons.rest_curl
    half = 0.5 * (rc.high - rc.low)
    rc.low = float(np.clip(knobs.rest_curl - half, 0.0, 1.0))
    rc.high = float(np.clip(knobs.rest_curl + half, 0.0, 1.0))
    return cfg


def apply_overrides(base: Any, overrides: Mapping[str, Any], prefix: str = "synth") -> Any:
    """A copy of the dataclass ``base`` with the nested ``overrides`` (a preset's ``synth:``
    mapping) applied; an unknown key is a :class:`ConfigError` naming it."""
    out = copy.deepcopy(base)
    names = {f.name for f in dataclasses.fields(out)}
    for key, value in overrides.items():
        if key not in names:
            raise ConfigError(f"{prefix}.{key}: unknown key; expected one of {sorted(names)}")
        current = getattr(out, key)
        if dataclasses.is_dataclass(current) and isinstance(value, Mapping):
            setattr(out, key, apply_overrides(current, value, f"{prefix}.{key}"))
        else:
            setattr(out, key, type(current)(value) if isinstance(current, (int, float)) else value)
    return out


@dataclass
class RealismCalibration:
    """Result of :func:`calibrate_realism`."""

    knobs: RealismKnobs
    config: GeneratorConfig
    objective: float
    """Search objective at ``knobs`` on the search seeds."""
    check_objective: float
    """The same on the check seeds (fresh clips)."""
    baseline_objective: float
    """The reference (the uncalibrated ``base`` unless given) on the check seeds."""
    distances: dict[str, dict[str, float]]
    """Per statistic: synthetic (calibrated, check seeds) vs real (:func:`distance_rows`;
    ``distance`` is the one compared)."""
    baseline_distances: dict[str, dict[str, float]]
    real_summary: dict[str, dict[str, float]]
    synth_summary: dict[str, dict[str, float]]
    baseline_summary: dict[str, dict[str, float]]
    evaluations: int
    seed: int
    time_factors: tuple[float, ...] | None
    not_closer: dict[str, str]
    """Statistics whose distance to real is not below the uncalibrated one's on the check
    seed, with why (:data:`UNMATCHABLE` for the reported ones)."""
    consistent_ranges: dict[str, tuple[float, float]]
    """Per knob, the range over the candidates within 25 % of the best objective: the settings
    these statistics cannot tell apart from the best."""
    trace: list[tuple[dict[str, float], float, dict[str, float]]] = field(default_factory=list)
    """(knobs, objective, distance per matched statistic) of every evaluated candidate, in order."""
    seeds: tuple[int, ...] = ()
    """The search seeds (pooled per candidate)."""
    check_seeds: tuple[int, ...] = ()
    """The fresh seeds the result and the default are compared on."""

    @property
    def closer_on_every_matched(self) -> bool:
        return not (set(self.not_closer) & set(MATCHED))


def _design(rng_seed: int, n: int, box: Mapping[str, tuple[float, float]]) -> list[dict[str, float]]:
    from scipy.stats import qmc

    names = list(box)
    unit = qmc.LatinHypercube(d=len(names), seed=rng_seed).random(n)
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    points = qmc.scale(unit, lo, hi) if (hi > lo).all() else lo + unit * (hi - lo)
    # 4 significant digits: the preset states the knobs exactly as they were evaluated
    return [{k: float(f"{v:.4g}") for k, v in zip(names, row)} for row in points]


def calibrate_realism(
    real: Mapping[str, np.ndarray],
    *,
    base: GeneratorConfig | None = None,
    seed: int = SEARCH_SEED,
    videos_per_gesture: int = 20,
    gestures: Sequence[str] = VIEW_MATCHED_GESTURES,
    ranges: Mapping[str, tuple[float, float]] = KNOB_RANGES,
    candidates: int = 48,
    rounds: int = 2,
    time_factors: Sequence[float] | None = None,
    seeds_per_candidate: int = SEEDS_PER_CANDIDATE,
    reference: GeneratorConfig | None = None,
) -> RealismCalibration:
    """Fit :class:`RealismKnobs` jointly to ``real``'s :data:`MATCHED` statistics.

    Parameters
    ----------
    real : mapping of str -> ndarray
        Realism statistics of the real clips (:func:`real_statistics`).
    base : GeneratorConfig, optional
        Starting configuration (default: the generator's defaults); everything but the knobs is
        kept, and so is every knob not in ``ranges``.
    seed : int
        First search seed (>= :data:`SEARCH_SEED` keeps it disjoint from reported seeds); all
        candidates share the seeds ``seed .. seed + seeds_per_candidate - 1`` (common random
        numbers, their clips pooled), the design's own draws use ``seed`` too, and the result is
        checked on the next ``seeds_per_candidate`` seeds.
    ranges : mapping knob -> (low, high)
        The searched box (default :data:`KNOB_RANGES`).
    candidates : int
        Points of the Latin hypercube per round.
    rounds : int
        Round 1 spans the box; each further round a box of half the width around the best so far.
        "Best": the fewest matched statistics *not* nearer the real hands than ``base``
        (:func:`distance_to_real`, search seeds), then the lowest objective. (The objective alone
        trades a statistic of wide real spread, jitter, for the others: the preset must be nearer
        on each, so each counts first.)
    time_factors : sequence of float, optional
        The real clips' re-timing factors (:func:`synthetic_statistics`).
    reference : GeneratorConfig, optional
        What the result must be nearer the real hands than, in the search's ranking and on the
        check seeds (default: ``base``). Refining some knobs of a fitted preset (``base``) keeps
        the generator's defaults as the reference, so the preset is still judged against them.

    Returns
    -------
    RealismCalibration
    """
    if seed < SEARCH_SEED:
        raise ConfigError(f"realism search seed must be >= {SEARCH_SEED} (disjoint from reported seeds), got {seed}")
    unknown = set(ranges) - {f.name for f in dataclasses.fields(RealismKnobs)}
    if unknown:
        raise ConfigError(f"unknown realism knob(s) {sorted(unknown)}")
    if candidates < 1 or rounds < 1 or seeds_per_candidate < 1:
        raise ConfigError(f"realism candidates, rounds and seeds_per_candidate must be >= 1, got {candidates}, "
                          f"{rounds}, {seeds_per_candidate}")
    search_seeds = tuple(range(seed, seed + seeds_per_candidate))
    check_seeds = tuple(range(seed + seeds_per_candidate, seed + 2 * seeds_per_candidate))
    base = base or GeneratorConfig()
    factors = tuple(float(f) for f in time_factors) if time_factors else None
    spreads = real_spreads(real, MATCHED)
    cache: dict[RealismKnobs, tuple[float, int]] = {}
    trace: list[tuple[dict[str, float], float, dict[str, float]]] = []
    start = RealismKnobs.of(base)
    floor: dict[str, float] = {}
    if reference is not None:  # else the start's distances, from its first evaluation below
        d = distance_to_real(pooled_statistics(reference, seeds=search_seeds, gestures=gestures,
                                               videos_per_gesture=videos_per_gesture, time_factors=factors),
                             real, names=MATCHED)
        floor.update({n: d[n] if np.isfinite(d[n]) else np.inf for n in MATCHED})

    def score(k: RealismKnobs) -> tuple[float, int]:
        """(objective, matched statistics not closer than the start's) on the search seeds."""
        if k not in cache:
            stats = pooled_statistics(apply_knobs(base, k), seeds=search_seeds, gestures=gestures,
                                      videos_per_gesture=videos_per_gesture, time_factors=factors)
            d = distance_to_real(stats, real, names=MATCHED)
            w = {n: d[n] if np.isfinite(d[n]) else np.inf for n in MATCHED}
            if not floor:
                floor.update(w)
            cache[k] = (objective(real, stats, spreads=spreads), sum(not w[n] < floor[n] for n in MATCHED))
            trace.append((k.as_dict(), cache[k][0], {n: float(v) for n, v in w.items()}))
        return cache[k]

    def better(a: tuple[float, int], b: tuple[float, int]) -> bool:
        # fewer matched statistics not nearer the real hands than the start's first; between
        # equals, the lower objective
        if a[1] != b[1]:
            return a[1] < b[1]
        return a[0] < b[0] - 1e-12

    knobs = start
    best = score(knobs)
    box = {k: (float(lo), float(hi)) for k, (lo, hi) in ranges.items()}
    for r in range(rounds):
        for point in _design(seed + r, candidates, box):
            candidate = dataclasses.replace(knobs, **point)
            s = score(candidate)
            if better(s, best):
                best, knobs = s, candidate
        # the next round: half the width, centred on the best, inside the original box
        box = {k: (max(ranges[k][0], getattr(knobs, k) - 0.25 * (hi - lo)),
                   min(ranges[k][1], getattr(knobs, k) + 0.25 * (hi - lo))) for k, (lo, hi) in box.items()}

    cfg = apply_knobs(base, knobs)
    kw = dict(seeds=check_seeds, gestures=gestures, videos_per_gesture=videos_per_gesture, time_factors=factors)
    check = pooled_statistics(cfg, **kw)
    before = pooled_statistics(base if reference is None else reference, **kw)
    distances = distance_rows(check, real)
    baseline = distance_rows(before, real)
    not_closer = {}
    for name in STATISTICS:
        d, b = distances[name]["distance"], baseline[name]["distance"]
        if not nearer(d, b):
            why = UNMATCHABLE.get(name) or _LIMITS.get(name, "the joint optimum trades it against the other "
                                                              "matched statistics")
            not_closer[name] = f"distance {d:.4g} on the check seeds against the uncalibrated {b:.4g}: {why}"
    near = [k for k, s, _ in trace if s <= 1.25 * best[0]]
    consistent = {name: (min(k[name] for k in near), max(k[name] for k in near)) for name in ranges}
    return RealismCalibration(
        knobs=knobs, config=cfg, objective=best[0],
        check_objective=objective(real, check, spreads=spreads),
        baseline_objective=objective(real, before, spreads=spreads),
        distances=distances, baseline_distances=baseline,
        real_summary=summary(real), synth_summary=summary(check), baseline_summary=summary(before),
        evaluations=len(cache), seed=seed, time_factors=factors, not_closer=not_closer,
        consistent_ranges=consistent, trace=trace, seeds=search_seeds, check_seeds=check_seeds,
    )
