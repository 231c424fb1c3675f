"""Tune the generator so that its hands *look* real: realism statistics, never the claim.

A pure function of the real statistics (:func:`repro.realism.sequence_statistics` of real
clips) and a base :class:`~repro.synth.generate.GeneratorConfig`: a small coordinate search
over the knobs that the scale-free 2-D statistics can see, minimising the sum over
:data:`MATCHED` of the Wasserstein distance between synthetic and real per-sequence values,
each divided by the real 10-90 % spread (so that no statistic's unit dominates). It never
computes a silhouette, a feature or an accuracy.

Knobs (:class:`RealismKnobs`):

* ``xy_noise_px`` -- the detector's image-plane noise (``sensor.xy_noise_px``; drives jitter
  and bone-length CV). The depth noise (``sensor.depth_noise_coeff``) and the 3-D detector
  jitter stay at the RealSense-class defaults: the real z is flat, so nothing here measures it.
* ``frame_dropout``, ``landmark_dropout`` -- the sensor's missing-frame / missing-point rates.
* ``rest_curl`` -- centre of the per-person resting finger curl (``persons.rest_curl``, width
  kept), which sets the finger spread.

Not tunable from these statistics: the per-person hand size (``persons.hand_scale``, the
generator's only anatomy variability; every statistic is divided by the hand size, so it is
invisible), the wrist's travel (the gestures' motion programs, 5 s clips against the
lexicon's ~1 s letters) and the dropout run lengths (the sensor drops frames independently).
They are reported, not matched.

Seeds: candidates are generated from ``seed`` (default :data:`SEARCH_SEED` = 100000) and checked
on ``seed + 1``; the reported runs use seeds 0-99, so the search never sees their data.
"""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from repro.data.lexicon import INTERPOLATED_LANGUAGES
from repro.data.table import LandmarkSet
from repro.errors import ConfigError
from repro.realism import NOISE_STATISTICS, STATISTICS, compare, statistics_of, summary
from repro.synth.generate import GeneratorConfig, SplitPlan, generate

__all__ = [
    "MATCHED", "VIEW_MATCHED_GESTURES", "SEARCH_SEED", "DEFAULT_GRIDS", "RealismKnobs",
    "RealismCalibration", "real_statistics", "apply_knobs", "apply_overrides", "synthetic_statistics", "objective",
    "calibrate_realism", "preset_text",
]

MATCHED: tuple[str, ...] = ("bone_cv", "jitter", "dropout_rate", "finger_spread")
"""Statistics the search matches (the others in :data:`repro.realism.STATISTICS` are reported)."""
VIEW_MATCHED_GESTURES: tuple[str, ...] = ("wave", "push")
"""Synthetic gestures compared with the real clips: their palm faces the camera, as a
fingerspelling hand does. ``pick`` and ``stack`` hold the palm down, seen edge-on by the
synthetic camera (2-D palm length 0.013 m against 0.085 m in 3-D), so any statistic divided by
the 2-D hand size is inflated for them by the view, not by the sensor."""
SEARCH_SEED = 100_000
"""First seed of the search; disjoint from the reported seeds (0-99)."""
DEFAULT_GRIDS: dict[str, tuple[float, ...]] = {
    "xy_noise_px": (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0),
    "frame_dropout": (0.0, 0.0005, 0.001, 0.002, 0.005, 0.01),
    "landmark_dropout": (0.0, 0.0001, 0.0002, 0.0005, 0.001, 0.005),
    "rest_curl": (0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4),
}


@dataclass(frozen=True)
class RealismKnobs:
    """The generator settings the search moves (see module docstring)."""

    xy_noise_px: float
    frame_dropout: float
    landmark_dropout: float
    rest_curl: float

    @classmethod
    def of(cls, cfg: GeneratorConfig) -> "RealismKnobs":
        rc = cfg.persons.rest_curl
        return cls(cfg.sensor.xy_noise_px, cfg.sensor.frame_dropout, cfg.sensor.landmark_dropout,
                   0.5 * (rc.low + rc.high))


def apply_knobs(base: GeneratorConfig, knobs: RealismKnobs) -> GeneratorConfig:
    """A copy of ``base`` with ``knobs`` set (``rest_curl``: the range moved to the new centre,
    width kept, clipped to [0, 1])."""
    cfg = copy.deepcopy(base)
    cfg.sensor.xy_noise_px = float(knobs.xy_noise_px)
    cfg.sensor.frame_dropout = float(knobs.frame_dropout)
    cfg.sensor.landmark_dropout = float(knobs.landmark_dropout)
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


def real_statistics(
    data: LandmarkSet, *, interpolated: Iterable[str] | None = INTERPOLATED_LANGUAGES
) -> tuple[dict[str, np.ndarray], bool]:
    """Realism statistics of real clips, noise statistics only where not re-interpolated.

    Returns the statistics (:data:`~repro.realism.NOISE_STATISTICS` set to NaN for clips of
    the ``interpolated`` languages, metadata column ``language``) and whether the noise
    statistics are certified free of interpolation: ``False`` when ``interpolated`` is None,
    i.e. unknown (the lexicon's case, :data:`repro.data.lexicon.INTERPOLATION_RULE`); they
    are then computed on every clip, and the caller must say so.
    """
    stats = statistics_of(data)
    if interpolated is None:
        return stats, False
    resampled = data.meta["language"].isin(set(interpolated)).to_numpy()
    for name in NOISE_STATISTICS:
        stats[name] = np.where(resampled, np.nan, stats[name])
    return stats, True


def _search_plan(base: GeneratorConfig, videos_per_gesture: int) -> GeneratorConfig:
    cfg = copy.deepcopy(base)
    cfg.splits = SplitPlan(
        train_persons=max(1, videos_per_gesture // 2), train_videos_per_gesture=videos_per_gesture,
        test_persons=0, test_videos_per_gesture=0, people_persons=0,
    )
    return cfg


def synthetic_statistics(
    cfg: GeneratorConfig, *, seed: int, gestures: Sequence[str] = VIEW_MATCHED_GESTURES,
    videos_per_gesture: int = 20,
) -> dict[str, np.ndarray]:
    """Realism statistics of ``videos_per_gesture`` synthetic clips per gesture of ``cfg``
    (training-split plan, two clips per person)."""
    data = generate(_search_plan(cfg, videos_per_gesture), seed=seed, gestures=list(gestures))
    return statistics_of(data)


def _spreads(real: Mapping[str, np.ndarray], names: Sequence[str]) -> dict[str, float]:
    out = {}
    for name in names:
        s = summary(real, names=[name])[name]
        # A statistic that is (almost) constant on the real side, like the dropout rate
        # (0 in 90 % of clips), is measured on an absolute floor instead of a zero spread.
        out[name] = max(s["q90"] - s["q10"], 0.01)
    return out


def objective(real: Mapping[str, np.ndarray], synth: Mapping[str, np.ndarray], *,
              names: Sequence[str] = MATCHED, spreads: Mapping[str, float] | None = None) -> float:
    """Sum over ``names`` of Wasserstein(synthetic, real) / real 10-90 % spread."""
    spreads = spreads or _spreads(real, names)
    d = compare(synth, real, names=names)
    return float(sum(d[n].wasserstein / spreads[n] for n in names))


@dataclass
class RealismCalibration:
    """Result of :func:`calibrate_realism`."""

    knobs: RealismKnobs
    config: GeneratorConfig
    objective: float
    """Search objective at ``knobs`` on the search seed."""
    check_objective: float
    """The same on ``seed + 1`` (fresh clips)."""
    baseline_objective: float
    """The uncalibrated ``base`` on ``seed + 1``."""
    distances: dict[str, dict[str, float]]
    """Per statistic: synthetic (calibrated, ``seed + 1``) vs real."""
    baseline_distances: dict[str, dict[str, float]]
    real_summary: dict[str, dict[str, float]]
    synth_summary: dict[str, dict[str, float]]
    evaluations: int
    seed: int
    trace: list[tuple[str, float, float]] = field(default_factory=list)
    """(knob, value, objective) of every evaluated candidate, in order."""


def calibrate_realism(
    real: Mapping[str, np.ndarray],
    *,
    base: GeneratorConfig | None = None,
    seed: int = SEARCH_SEED,
    videos_per_gesture: int = 20,
    gestures: Sequence[str] = VIEW_MATCHED_GESTURES,
    grids: Mapping[str, Sequence[float]] = DEFAULT_GRIDS,
    rounds: int = 2,
) -> RealismCalibration:
    """Coordinate search of :class:`RealismKnobs` matching ``real``'s :data:`MATCHED` statistics.

    Parameters
    ----------
    real : mapping of str -> ndarray of shape (n_real,)
        Per-sequence realism statistics of the real clips.
    base : GeneratorConfig, optional
        Starting configuration (default: the generator's defaults); everything but the knobs
        is kept.
    seed : int
        Search seed (>= :data:`SEARCH_SEED` keeps it disjoint from reported seeds); all
        candidates share it (common random numbers), the result is checked on ``seed + 1``.
    videos_per_gesture, gestures : the synthetic sample per candidate.
    grids : mapping knob -> candidate values
    rounds : int
        Passes over the knobs; each pass sets every knob, in turn, to its grid value with the
        lowest objective given the others.

    Returns
    -------
    RealismCalibration
    """
    if seed < SEARCH_SEED:
        raise ConfigError(f"realism search seed must be >= {SEARCH_SEED} (disjoint from reported seeds), got {seed}")
    unknown = set(grids) - {f.name for f in dataclasses.fields(RealismKnobs)}
    if unknown:
        raise ConfigError(f"unknown realism knob(s) {sorted(unknown)}")
    base = base or GeneratorConfig()
    spreads = _spreads(real, MATCHED)
    knobs = RealismKnobs.of(base)
    cache: dict[RealismKnobs, float] = {}
    trace: list[tuple[str, float, float]] = []

    def score(k: RealismKnobs) -> float:
        if k not in cache:
            stats = synthetic_statistics(apply_knobs(base, k), seed=seed, gestures=gestures,
                                         videos_per_gesture=videos_per_gesture)
            cache[k] = objective(real, stats, spreads=spreads)
        return cache[k]

    best = score(knobs)
    for _ in range(rounds):
        moved = False
        for name, values in grids.items():
            for value in values:
                candidate = dataclasses.replace(knobs, **{name: float(value)})
                s = score(candidate)
                trace.append((name, float(value), s))
                if s < best - 1e-12:
                    best, knobs, moved = s, candidate, True
        if not moved:
            break

    cfg = apply_knobs(base, knobs)
    check = synthetic_statistics(cfg, seed=seed + 1, gestures=gestures, videos_per_gesture=videos_per_gesture)
    before = synthetic_statistics(base, seed=seed + 1, gestures=gestures, videos_per_gesture=videos_per_gesture)
    return RealismCalibration(
        knobs=knobs, config=cfg, objective=best,
        check_objective=objective(real, check, spreads=spreads),
        baseline_objective=objective(real, before, spreads=spreads),
        distances={k: v.to_dict() for k, v in compare(check, real).items()},
        baseline_distances={k: v.to_dict() for k, v in compare(before, real).items()},
        real_summary=summary(real), synth_summary=summary(check),
        evaluations=len(cache), seed=seed, trace=trace,
    )


def _g(x: float) -> str:
    return f"{x:.4g}"


def preset_text(result: RealismCalibration, *, provenance: str, real_note: str) -> str:
    """The ``conf/data/realistic.yaml`` preset: the knobs as ``synth`` overrides of the
    synthetic defaults, with matched statistics and real targets recorded as comments (the
    data config's schema has no free-form keys)."""
    import yaml  # PyYAML comes with Hydra; only the shell writes presets

    k = result.knobs
    cfg = result.config
    lines = [
        "# Synthetic data whose hands match real MediaPipe hand statistics -- WRITTEN BY `repro calibrate",
        "# target=realism realism.install=true` (repro.realism_calibration.calibrate_realism); rerun, do not edit.",
        f"# {provenance}",
        f"# Real targets: {real_note}",
        f"# Search: seed {result.seed} (disjoint from reported seeds 0-99), {result.evaluations} candidates,",
        f"# gestures {list(VIEW_MATCHED_GESTURES)} (palm towards the camera); checked on seed {result.seed + 1}.",
        f"# Objective (sum of Wasserstein / real 10-90% spread over {list(MATCHED)}):",
        f"#   uncalibrated {_g(result.baseline_objective)} -> calibrated {_g(result.check_objective)}.",
        "# statistic: real median [q10, q90] | calibrated median | W1 calibrated (uncalibrated) | KS",
    ]
    for name in STATISTICS:
        r, s = result.real_summary[name], result.synth_summary[name]
        d, b = result.distances[name], result.baseline_distances[name]
        tag = "matched" if name in MATCHED else "reported, not matched"
        lines.append(
            f"#   {name} ({tag}): {_g(r['median'])} [{_g(r['q10'])}, {_g(r['q90'])}] | {_g(s['median'])} | "
            f"{_g(d['wasserstein'])} ({_g(b['wasserstein'])}) | {_g(d['ks'])}"
        )
    lines += [
        "# Depth noise (sensor.depth_noise_coeff, detector_jitter_m) stays at the RealSense-class",
        "# defaults: the real z is flat, nothing here measures it. Person hand size is not tuned",
        "# (scale-free statistics cannot see it). No silhouette or accuracy was computed.",
    ]
    body = {
        "defaults": ["synthetic", "_self_"],
        # the preset matches hand statistics, not a claim: no calibrated_claims; runs on it
        # save the realism evidence (realism.json) for the report
        "realism_evidence": True,
        # the search and check seeds: a run on one of them is refused (repro.replicates)
        "calibration_seeds": [int(result.seed), int(result.seed) + 1],
        "synth": {
            "sensor": {
                "xy_noise_px": float(k.xy_noise_px),
                "frame_dropout": float(k.frame_dropout),
                "landmark_dropout": float(k.landmark_dropout),
            },
            "persons": {"rest_curl": {"low": cfg.persons.rest_curl.low, "high": cfg.persons.rest_curl.high}},
        },
    }
    return "\n".join(lines) + "\n" + yaml.safe_dump(body, sort_keys=False)
