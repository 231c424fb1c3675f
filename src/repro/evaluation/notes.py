"""Reviewer notes: the checks a careful reader of the paper would ask for, measured by the run.

The report (:mod:`repro.app.report`) never recomputes anything, so every number its "Reviewer
notes" section shows is produced here, at run time, from the fitted experiment, and written
into ``results.json`` under ``reviewer_notes`` (plus ``silhouette_samples.csv`` for the
per-sample silhouette plot). The stage is switched by ``notes.enabled`` and costs a few
tenths of a second on the default data (two extra fits on the same landmarks).

Four notes:

``time_order``
    The paper's feature is the per-landmark variance over the clip, which is invariant to the
    order of the frames: a clip played backwards has the same features and therefore the same
    prediction (a pull looks like a push). Measured: the held-out clips are reversed in time,
    re-featurised and re-classified by the fitted model; the share of unchanged predictions and
    the largest feature change are recorded -- for the variance feature and for the
    order-dependent ``temporal`` feature (fitted on the same data for the comparison).
``silhouette``
    The paper's Silhouette score labels each point by the model's own most responsible
    component, so it measures how compact the model's clusters are, not whether they are the
    gestures; and it treats the 21 landmarks of one video -- strongly correlated -- as 21
    independent points. Recorded beside it: the silhouette under the true gesture labels,
    ARI/NMI and accuracy against the gestures, a video-level silhouette (one point per video),
    and the share of the per-sample silhouette variance that lies between videos.
``mapping``
    The GMM's components only become gestures through a mapping that uses the training labels;
    the contingency table, the mapping used, how many training points agree with it, and what
    the other mapping rule would have given.
``z_reference``
    MediaPipe reports z relative to the wrist, which removes motion along the optical axis (the
    push). The experiment is refitted under the other z convention on the same landmarks and
    the metrics of both are recorded.
"""
from __future__ import annotations

import copy
import logging
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from repro.config import FeatureKind, Normalisation, RunConfig, ZReference
from repro.errors import ReproError
from repro.evaluation.metrics import accuracy_with_interval, cluster_agreement, silhouette
from repro.run.manifest import SILHOUETTE_SAMPLES_FILE
from repro.model.voting import map_components
from repro.evaluation.stats import proportion_interval
from repro.run.experiment import Experiment, fit_experiment

__all__ = ["PAPER_REALTIME", "reviewer_notes"]

log = logging.getLogger("repro.evaluation.notes")

PAPER_REALTIME = (48, 50)
"""The paper's real-time test: 48 of 50 persons' gestures recognised (Sec. V-B)."""

_TIME_ORDER_KINDS = ("variance", "temporal")
_SILHOUETTE_SPLITS = ("train", "test")


@contextmanager
def _quiet(logger_name: str = "repro.run.pipeline"):
    """Silence the pipeline's stage log while the notes refit (it would read as a second run)."""
    logger = logging.getLogger(logger_name)
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def _refit(exp: Experiment, cfg: RunConfig, **features) -> Experiment:
    """The same experiment on the same landmarks with some feature settings changed."""
    cfg2 = replace(cfg, features=replace(cfg.features, **features))
    with _quiet():
        return fit_experiment(cfg2, loaded=exp.loaded)


def _kind(exp: Experiment) -> str:
    return str(exp.extractor.kind)


# --------------------------------------------------------------------------- time order


def _time_order_one(exp: Experiment, splits: list[str]) -> dict[str, Any]:
    data = exp.loaded.data
    truth = exp.meta["gesture"].to_numpy()
    out: dict[str, Any] = {"splits": {}}
    worst = 0.0
    for split in splits:
        mask = exp.mask(split)
        if not mask.any():
            out["splits"][split] = None
            continue
        reversed_clips = data.landmarks[mask][:, ::-1]
        feats = exp.normaliser.transform(exp.extractor.transform(reversed_clips))
        change = np.abs(feats - exp.normalised[mask])
        worst = max(worst, float(change.max()))
        pred_rev = exp.classifier.predict(feats)
        pred = exp.predicted[mask]
        same = int((pred_rev == pred).sum())
        out["splits"][split] = {
            "n_clips": int(mask.sum()),
            "same_prediction": same,
            "agreement": same / int(mask.sum()),
            "accuracy_original": accuracy_with_interval(truth[mask], pred)["accuracy"],
            "accuracy_reversed": accuracy_with_interval(truth[mask], pred_rev)["accuracy"],
            "max_abs_feature_change": float(change.max()),
            "mean_abs_feature_change": float(change.mean()),
            "mean_abs_feature": float(np.abs(exp.normalised[mask]).mean()),
        }
    out["max_abs_feature_change"] = worst
    return out


def _time_order(exp: Experiment, cfg: RunConfig, splits: list[str]) -> dict[str, Any]:
    kinds = list(dict.fromkeys([_kind(exp), *_TIME_ORDER_KINDS]))
    features = {}
    for kind in kinds:
        if kind == _kind(exp):
            other = exp
        else:
            changes: dict[str, Any] = {"kind": FeatureKind(kind)}
            if kind == "temporal" and cfg.features.normalise == Normalisation.log_zscore:
                changes["normalise"] = Normalisation.zscore  # the signed temporal feature has no log
            try:
                other = _refit(exp, cfg, **changes)
            except ReproError as exc:
                features[kind] = {"error": str(exc), "from_run_model": False}
                continue
        entry = _time_order_one(other, splits)
        entry["from_run_model"] = other is exp
        entry["normalise"] = str(other.normaliser.method)
        features[kind] = entry
    return {"run_kind": _kind(exp), "features": features}


# --------------------------------------------------------------------------- silhouette


def _between_video_share(values: np.ndarray, groups: np.ndarray) -> float | None:
    """Share of the variance of ``values`` explained by their video (eta squared).

    Near 1: the landmarks of one video move together, so 21 x n points carry little more
    information than n videos.
    """
    total = float(((values - values.mean()) ** 2).sum())
    if total == 0:
        return None
    frame = pd.DataFrame({"v": values, "g": groups})
    stats = frame.groupby("g", sort=False)["v"].agg(["mean", "size"])
    between = float((stats["size"] * (stats["mean"] - values.mean()) ** 2).sum())
    return between / total


def _silhouette(exp: Experiment, cfg: RunConfig, metrics: dict) -> tuple[dict[str, Any], pd.DataFrame]:
    from sklearn.metrics import silhouette_samples

    clf = exp.classifier
    meta = exp.meta
    truth = meta["gesture"].to_numpy()
    components = exp.decision["components"]
    voters = components.shape[1]
    metric = cfg.metrics.silhouette_metric
    notes: dict[str, Any] = {"n_voters_per_video": int(voters), "granularity": clf.granularity, "splits": {}}
    frames = []
    for split in _SILHOUETTE_SPLITS:
        mask = exp.mask(split)
        if not mask.any():
            notes["splits"][split] = None
            continue
        points = clf.points(exp.normalised[mask])
        labels = components[mask].reshape(-1)
        point_truth = np.repeat(truth[mask], voters)
        true_score, true_reason = silhouette(points, point_truth, metric=metric)
        vectors = exp.normalised[mask].reshape(int(mask.sum()), -1)
        video_score, video_reason = silhouette(vectors, exp.predicted[mask], metric=metric)
        entry = {
            "n_points": int(len(points)),
            "n_videos": int(mask.sum()),
            "silhouette_model_labels": metrics.get(f"silhouette_{split}"),
            "silhouette_true_labels": true_score,
            "silhouette_video_level": video_score,
            "ari": metrics.get(f"ari_{split}"),
            "nmi": metrics.get(f"nmi_{split}"),
            "accuracy": metrics.get(f"accuracy_{split}"),
            "between_video_share": None,
            "undefined": {k: r for k, r in (("true_labels", true_reason), ("video_level", video_reason)) if r},
        }
        if len(np.unique(labels)) >= 2 and len(np.unique(labels)) <= len(labels) - 1:
            samples = silhouette_samples(points, labels, metric=metric)
            video_ids = np.repeat(meta["video_id"].to_numpy()[mask], voters)
            if voters > 1:
                entry["between_video_share"] = _between_video_share(samples, video_ids)
            frames.append(
                pd.DataFrame(
                    {
                        "split": split,
                        "video_id": video_ids,
                        "landmark": np.tile(np.arange(voters), int(mask.sum())),
                        "component": labels,
                        "gesture": point_truth,
                        "silhouette": samples,
                    }
                )
            )
        notes["splits"][split] = entry
    columns = ["split", "video_id", "landmark", "component", "gesture", "silhouette"]
    samples_frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=columns)
    return notes, samples_frame


# --------------------------------------------------------------------------- mapping


def _mapping(exp: Experiment, cfg: RunConfig) -> dict[str, Any]:
    clf = exp.classifier
    classes = [str(c) for c in clf.classes_]
    contingency = np.asarray(clf.contingency_)
    mapping = np.asarray(clf.mapping_)
    truth = exp.meta["gesture"].to_numpy()
    components = []
    for k in range(contingency.shape[0]):
        size = int(contingency[k].sum())
        mapped = int(mapping[k])
        components.append(
            {
                "component": k,
                "n_train_points": size,
                "mapped_to": classes[mapped] if mapped >= 0 else None,
                "majority_gesture": classes[int(contingency[k].argmax())] if size else None,
                "share_of_mapped_gesture": (float(contingency[k, mapped]) / size) if size and mapped >= 0 else None,
            }
        )
    used_classes = {int(m) for m in mapping if m >= 0}
    agreeing = int(sum(contingency[k, m] for k, m in enumerate(mapping) if m >= 0))
    total = int(contingency.sum())
    rule = clf.mapping
    other_rule = "majority" if rule == "hungarian" else "hungarian"
    other_mapping = map_components(contingency, other_rule)
    alternative: dict[str, Any] = {
        "rule": other_rule,
        "mapping": {str(k): classes[int(c)] for k, c in enumerate(other_mapping)},
        "same_as_used": bool(np.array_equal(other_mapping, mapping)),
        "accuracy": {},
    }
    if not alternative["same_as_used"]:
        alt = copy.copy(clf)  # shallow: only mapping_ differs, the fitted arrays are shared
        alt.mapping_ = other_mapping
        predicted = alt.predict(exp.normalised)
        for split in ("test", "people"):
            mask = exp.mask(split)
            if mask.any():
                alternative["accuracy"][split] = float((predicted[mask] == truth[mask]).mean())
    return {
        "rule": rule,
        "uses_training_labels": True,
        "classes": classes,
        "contingency": contingency.tolist(),
        "components": components,
        "one_to_one": bool(len(mapping) == len(classes) and len(used_classes) == len(classes)),
        "gestures_without_component": [c for i, c in enumerate(classes) if i not in used_classes],
        "train_points_agreeing": agreeing,
        "train_points": total,
        "agreement": agreeing / total if total else None,
        "alternative": alternative,
    }


# --------------------------------------------------------------------------- z convention


def _z_dims(d: int) -> list[int]:
    """Feature columns that come from z (every third one: x, y, z per segment)."""
    return [j for j in range(d) if j % 3 == 2]


def _summary(exp: Experiment, cfg: RunConfig) -> dict[str, Any]:
    clf = exp.classifier
    classes = [str(c) for c in clf.classes_]
    truth = exp.meta["gesture"].to_numpy()
    components = exp.decision["components"]
    voters = components.shape[1]
    out: dict[str, Any] = {"accuracy": {}, "recall": {}, "silhouette": {}, "ari": {}}
    for split in ("train", "test", "people"):
        mask = exp.mask(split)
        if not mask.any():
            continue
        pred = exp.predicted[mask]
        out["accuracy"][split] = float((pred == truth[mask]).mean())
        out["recall"][split] = {
            c: (float((pred[truth[mask] == c] == c).mean()) if (truth[mask] == c).any() else None) for c in classes
        }
        if split in _SILHOUETTE_SPLITS:
            labels = components[mask].reshape(-1)
            out["silhouette"][split] = silhouette(
                clf.points(exp.normalised[mask]), labels, metric=cfg.metrics.silhouette_metric
            )[0]
            out["ari"][split] = cluster_agreement(np.repeat(truth[mask], voters), labels)["ari"]
    train = exp.mask("train")
    raw = exp.features[train]
    z = _z_dims(raw.shape[2])
    out["mean_abs_raw_z_feature"] = {
        c: float(np.abs(raw[truth[train] == c][..., z]).mean()) for c in classes if (truth[train] == c).any()
    }
    return out


def _z_reference(exp: Experiment, cfg: RunConfig) -> dict[str, Any]:
    used = str(exp.extractor.z_reference)
    other = "wrist" if used == "camera" else "camera"
    out: dict[str, Any] = {"used": used, "other": other, "conventions": {used: _summary(exp, cfg)}, "error": None}
    try:
        alt = _refit(exp, cfg, z_reference=ZReference(other))
    except ReproError as exc:  # e.g. a model that cannot be fitted without depth variation
        out["error"] = str(exc)
        return out
    out["conventions"][other] = _summary(alt, cfg)
    return out


# --------------------------------------------------------------------------- entry point


def reviewer_notes(exp: Experiment, cfg: RunConfig, metrics: dict) -> tuple[dict[str, Any], pd.DataFrame]:
    """Compute every reviewer note of a fitted experiment.

    Parameters
    ----------
    exp : Experiment
        The run's fitted experiment.
    cfg : RunConfig
        Its configuration (``notes.splits`` chooses the clips that are time-reversed).
    metrics : dict
        The run's metrics (silhouette, ARI/NMI and accuracy are quoted, not recomputed).

    Returns
    -------
    notes : dict
        The ``reviewer_notes`` section of results.json.
    samples : DataFrame
        Per-sample silhouette values (``silhouette_samples.csv``).
    """
    splits = [s for s in cfg.notes.splits]
    sil, samples = _silhouette(exp, cfg, metrics)
    correct, n = PAPER_REALTIME
    low, high = proportion_interval(correct, n)
    notes = {
        "enabled": True,
        "time_order": _time_order(exp, cfg, splits),
        "silhouette": sil,
        "mapping": _mapping(exp, cfg),
        "z_reference": _z_reference(exp, cfg),
        "paper_realtime": {"correct": correct, "n": n, "accuracy": correct / n, "ci_low": low, "ci_high": high},
        "files": [SILHOUETTE_SAMPLES_FILE],
    }
    return notes, samples
