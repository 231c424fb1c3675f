"""Leave-one-person-out cross-validation (``eval=lopo``).

The paper's test persons are few (2 in Table IV), so one hold-out split says little about how
the recogniser generalises to a *new person* -- the unit that matters for a gesture interface.
Here every person of the pool is held out once: the normaliser and the GMM (with its
component-to-gesture mapping) are fitted on everyone else's videos, and the held-out person's
videos are classified. The pooled accuracy gets a Wilson interval over all held-out videos;
the fold accuracies give the person-to-person spread.

Core module: arrays and a classifier factory in, plain dicts out (no Hydra, no MLflow).
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import pandas as pd

from repro.errors import ConfigError
from repro.features import PointNormaliser
from repro.evaluation.metrics import accuracy_with_interval, silhouette

__all__ = ["leave_one_person_out"]


def leave_one_person_out(
    features: np.ndarray,
    meta: pd.DataFrame,
    make_classifier: Callable[[], object],
    *,
    splits: Sequence[str] = ("train", "test"),
    normalise: str = "zscore",
    silhouette_metric: str = "euclidean",
) -> tuple[list[dict], dict[str, float | None], dict[str, str]]:
    """Leave-one-person-out folds over the persons of ``splits``.

    Parameters
    ----------
    features : ndarray of shape (n_videos, n_landmarks, d)
        Raw (un-normalised) features of every video.
    meta : DataFrame
        ``person_id``, ``gesture`` and ``split`` per video, row-aligned with ``features``.
    make_classifier : callable
        Returns a fresh, unfitted :class:`~repro.model.classifier.GestureGMMClassifier`.
    splits : sequence of str
        Splits whose videos form the pool.
    normalise : str
        :class:`~repro.features.PointNormaliser` method, refitted on each fold's training persons.
    silhouette_metric : str

    Returns
    -------
    folds : list of dict
        One per held-out person: ``person_id, n_videos, correct, accuracy, silhouette``.
    metrics : dict
        ``lopo_n_folds``, ``lopo_accuracy`` (pooled) with ``_ci_low``/``_ci_high``,
        ``lopo_accuracy_fold_mean``/``_std``/``_min``, ``lopo_silhouette_mean``.
    undefined : dict
        Reasons for metrics that are None.
    """
    pool = meta["split"].isin(list(splits)).to_numpy()
    persons = list(dict.fromkeys(meta.loc[pool, "person_id"]))
    if len(persons) < 2:
        raise ConfigError(
            f"eval=lopo needs at least 2 persons in splits {list(splits)}, found {len(persons)}"
        )
    person = meta["person_id"].to_numpy()
    truth = meta["gesture"].to_numpy()
    folds: list[dict] = []
    all_true: list[str] = []
    all_pred: list[str] = []
    for p in persons:
        held = pool & (person == p)
        train = pool & ~held
        if len(np.unique(truth[train])) < len(np.unique(truth[pool])):
            # Without every gesture among the training persons the mapping cannot name it.
            missing = sorted(set(truth[pool]) - set(truth[train]))
            raise ConfigError(f"eval=lopo: without person {p} no training video shows {missing}")
        norm = PointNormaliser(normalise).fit(features[train])
        clf = make_classifier()
        clf.fit(norm.transform(features[train]), truth[train])
        x_held = norm.transform(features[held])
        decision = clf.decide(x_held)
        pred = clf.classes_[decision["predicted"]]
        points = clf.points(x_held)
        score, _ = silhouette(points, decision["components"].reshape(-1), metric=silhouette_metric)
        correct = int((pred == truth[held]).sum())
        folds.append({
            "person_id": str(p), "n_videos": int(held.sum()), "correct": correct,
            "accuracy": correct / int(held.sum()), "silhouette": score,
        })
        all_true += list(truth[held])
        all_pred += list(pred)
    acc = accuracy_with_interval(all_true, all_pred)
    fold_acc = np.array([f["accuracy"] for f in folds])
    sils = [f["silhouette"] for f in folds if f["silhouette"] is not None]
    metrics: dict[str, float | None] = {
        "lopo_n_folds": len(folds),
        "lopo_accuracy": acc["accuracy"],
        "lopo_accuracy_ci_low": acc["ci_low"],
        "lopo_accuracy_ci_high": acc["ci_high"],
        "lopo_accuracy_fold_mean": float(fold_acc.mean()),
        "lopo_accuracy_fold_std": float(fold_acc.std(ddof=1)),
        "lopo_accuracy_fold_min": float(fold_acc.min()),
        "lopo_silhouette_mean": float(np.mean(sils)) if sils else None,
    }
    undefined = {} if sils else {"lopo_silhouette_mean": "undefined in every fold (one cluster per person)"}
    return folds, metrics, undefined
