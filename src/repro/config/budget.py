"""What a run will cost, estimated from its config before any work, and the budget it must fit.

A synthetic run holds every clip's landmarks as one float64 array (videos x frames x 21 x 3) and
works through it a bounded number of times; both follow from the config alone. A value that
would grow this beyond the budget (``data.synth.n_frames=1000000000``, a billion training videos,
``metrics.timing_repeats=1000000000``) is refused in one line naming the fields, before a file
is written, instead of ending hours later in a ``MemoryError`` or never.

The budget is ``budget.memory_gib`` and ``budget.operations`` (:class:`repro.config.BudgetConfig`,
defaults :data:`DEFAULT_MEMORY_GIB` and :data:`DEFAULT_OPERATIONS`); raise them for a larger
machine or a longer run.

Imported data (tables, ``.pose`` files, clips) are sized by their readers, which cap a clip's
frames (``data.max_frames``); this module estimates synthetic data only.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from repro.errors import ConfigError

__all__ = ["DEFAULT_MEMORY_GIB", "DEFAULT_OPERATIONS", "LANDMARK_COPIES", "Estimate", "synthetic_videos",
           "estimate", "check_budget"]

DEFAULT_MEMORY_GIB = 8.0
"""Estimated peak memory a run may need (a third of a 24 GiB machine that others share)."""
DEFAULT_OPERATIONS = 1e10
"""Landmark operations a run may take (see :class:`Estimate`); the default protocol takes about
2.7e6 of them, ``experiment=paper_tables`` (20 seeds) about 5.4e7."""
LANDMARK_COPIES = 3.5
"""Peak resident bytes per byte of the landmark array: the array, the noisy and normalised
copies and the features made from it (the slope of peak RSS over the array's size between 150 and
1500 frames of the default protocol)."""
_GIB = 2**30
_LANDMARKS = 21
_COORDS = 3


@dataclass(frozen=True)
class Estimate:
    """A run's estimated size: peak bytes of its landmark data and its landmark operations.

    An operation is one landmark in one frame generated or featurised, or one feature point in
    one EM iteration; ``fields`` names the config keys the estimate grows with.
    """

    bytes: float
    operations: float
    fields: tuple[str, ...]


def synthetic_videos(synth: Any, n_gestures: int) -> dict[str, int]:
    """Videos per split of a synthetic dataset (the counts :func:`repro.synth.generate.plan_videos`
    makes rows for)."""
    s = synth.splits
    return {
        "train": n_gestures * s.train_videos_per_gesture,
        "test": n_gestures * s.test_videos_per_gesture if s.test_videos_per_gesture else 0,
        "people": s.people_persons * s.people_gestures_per_person,
    }


_SIZE_FIELDS = ("data.synth.n_frames", "data.synth.splits.train_videos_per_gesture",
                "data.synth.splits.test_videos_per_gesture", "data.synth.splits.people_persons",
                "data.synth.splits.people_gestures_per_person")


def estimate(settings: Any) -> Estimate | None:
    """The estimate of a command's config (``None``: its data are not synthetic)."""
    data = getattr(settings, "data", None)
    if data is None or getattr(data.source, "value", data.source) != "synthetic":
        return None
    videos = synthetic_videos(data.synth, len(data.gestures))
    n_videos, frames = sum(videos.values()), data.synth.n_frames
    seeds, parallel = 1, 1
    fields = list(_SIZE_FIELDS)
    ev = getattr(settings, "eval", None)
    if ev is not None:
        seeds, parallel = ev.n_seeds, max(1, min(ev.workers, ev.n_seeds))
        fields += ["eval.n_seeds", "eval.workers"]
    landmark_frames = n_videos * frames * _LANDMARKS
    operations = float(landmark_frames)
    metrics, model = getattr(settings, "metrics", None), getattr(settings, "model", None)
    if metrics is not None:  # each repeat featurises and recognises the held-out clips again
        timed = videos["test"] or videos["people"]
        operations += metrics.timing_repeats * timed * frames * _LANDMARKS
        fields.append("metrics.timing_repeats")
    if model is not None:  # every start may run max_iter iterations over every training point
        operations += model.n_init * model.max_iter * videos["train"] * _LANDMARKS
        fields += ["model.n_init", "model.max_iter"]
    s = data.synth.splits
    persons = s.train_persons + s.test_persons + s.people_persons  # one float64 per trait each
    traits = len(dataclasses.fields(data.synth.persons))
    fields += ["data.synth.splits.train_persons", "data.synth.splits.test_persons"]
    nbytes = (LANDMARK_COPIES * landmark_frames * _COORDS * 8 + persons * traits * 8) * parallel
    return Estimate(bytes=nbytes, operations=operations * seeds, fields=tuple(fields))


def _default(owner: Any, name: str) -> Any:
    f = next((f for f in dataclasses.fields(owner) if f.name == name), None)
    if f is None:
        return None
    return f.default_factory() if f.default is dataclasses.MISSING else f.default


def _grown(settings: Any, fields: tuple[str, ...]) -> str:
    """The fields set above their schema defaults (the ones a user would lower), as ``key=value``."""
    shown = []
    for key in fields:
        node, parts = settings, key.split(".")
        for part in parts[:-1]:
            node = getattr(node, part, None)
        value = getattr(node, parts[-1], None)
        base = _default(node, parts[-1]) if dataclasses.is_dataclass(node) else None
        if value is not None and base is not None and value > base:
            shown.append(f"{key}={value}")
    return ", ".join(shown) or ", ".join(fields)


def check_budget(settings: Any) -> Estimate | None:
    """Refuse a config whose estimate exceeds its ``budget`` (one line naming the fields).

    Raises
    ------
    ConfigError
        ``<fields>: the run would need about X GiB ...; budget.memory_gib=Y``.
    """
    est = estimate(settings)
    budget = getattr(settings, "budget", None)
    if est is None or budget is None:
        return est
    if est.bytes > budget.memory_gib * _GIB:
        raise ConfigError(
            f"{_grown(settings, est.fields)}: the run would hold about {est.bytes / _GIB:.3g} GiB of landmark data, "
            f"more than budget.memory_gib={budget.memory_gib:g}; lower these values or raise budget.memory_gib")
    if est.operations > budget.operations:
        raise ConfigError(
            f"{_grown(settings, est.fields)}: the run would take about {est.operations:.3g} landmark operations, "
            f"more than budget.operations={budget.operations:g}; lower these values or raise budget.operations")
    return est
