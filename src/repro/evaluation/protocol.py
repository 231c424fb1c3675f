"""Evaluation of a fitted experiment: metrics per split, baselines, Table II, folds, claims.

:func:`evaluate` returns the results dict (written once as results.json). Its deterministic,
expensive part (silhouettes, baselines, leave-one-person-out folds) is one cached stage under
the model's key; the timings are always measured afresh.
"""
from __future__ import annotations

import logging
from typing import Any

import numpy as np

from repro.evaluation.baselines import KMeansBaseline, fit_reference, fit_svm
from repro.store.cache import CacheEntry, StageCache
from repro.claims import judge_claims
from repro.config import EvalMode, RunConfig, as_plain
from repro.evaluation.crossval import leave_one_person_out
from repro.data.schema import LANDMARK_NAMES, SPLITS
from repro.errors import ConfigError
from repro.run.experiment import TIMING_METRICS, Experiment, build_classifier
from repro.run.extensions import Extensions
from repro.evaluation.metrics import (
    accuracy_with_interval,
    best_time,
    cluster_agreement,
    confusion,
    per_class_scores,
    silhouette,
)
from repro.run.stages import cached_stage, timed
from repro.evaluation.variance_axes import AXES, axis_share_metrics

__all__ = ["evaluate", "judge", "replicate_metrics"]

log = logging.getLogger("repro.run.pipeline")


def _split_metrics(
    exp: Experiment, metrics: dict, undefined: dict, tables: dict, metric: str, people_silhouette: bool
) -> None:
    clf = exp.classifier
    classes = [str(c) for c in clf.classes_]
    meta = exp.meta
    predicted = exp.predicted
    truth = meta["gesture"].to_numpy()
    components = exp.decision["components"]  # (n, voters)
    n_voters = components.shape[1]
    for split in SPLITS:
        mask = exp.mask(split)
        metrics[f"n_{split}_videos"] = int(mask.sum())
        if not mask.any():
            for key in (f"accuracy_{split}", f"silhouette_{split}", f"ari_{split}", f"nmi_{split}"):
                metrics[key] = None
                undefined[key] = f"no videos in split '{split}'"
            continue
        acc = accuracy_with_interval(truth[mask], predicted[mask])
        metrics[f"accuracy_{split}"] = acc["accuracy"]
        metrics[f"accuracy_{split}_correct"] = acc["correct"]
        metrics[f"accuracy_{split}_ci_low"] = acc["ci_low"]
        metrics[f"accuracy_{split}_ci_high"] = acc["ci_high"]
        points = clf.points(exp.normalised[mask])
        labels = components[mask].reshape(-1)
        if split != "people" or people_silhouette:
            score, reason = silhouette(points, labels, metric=metric)
            metrics[f"silhouette_{split}"] = score
            if reason:
                undefined[f"silhouette_{split}"] = f"{split}: {reason}"
        agree = cluster_agreement(np.repeat(truth[mask], n_voters), labels)
        metrics[f"ari_{split}"] = agree["ari"]
        metrics[f"nmi_{split}"] = agree["nmi"]
        tables["confusion"][split] = confusion(truth[mask], predicted[mask], classes)
        tables["per_class"][split] = per_class_scores(truth[mask], predicted[mask], classes)
    metrics["n_people_persons"] = int(meta.loc[exp.mask("people"), "person_id"].nunique())
    metrics["n_train_points"] = int(exp.mask("train").sum() * n_voters)
    metrics["n_frames"] = exp.loaded.data.n_frames
    metrics["n_components"] = int(clf.n_components_)
    metrics["em_n_iter"] = int(clf.n_iter_)
    metrics["em_converged"] = int(bool(clf.converged_))
    metrics["em_lower_bound"] = float(clf.lower_bound_)
    # every EM start's end (interpretation em_restarts): how often one start alone would have
    # landed in a worse optimum than the one kept
    metrics["em_n_starts"] = int(len(clf.start_log_likelihoods_))
    metrics["em_n_worse_starts"] = int(clf.n_worse_starts_)
    if exp.features.shape[1:] == (len(LANDMARK_NAMES), len(AXES)):  # per-axis features (Fig. 4 / 6)
        gestures = meta["gesture"].to_numpy()
        for split, prefix in (("train", "axis_share_train"), ("test", "axis_share_test")):
            mask = exp.mask(split)
            if mask.any():
                metrics.update(axis_share_metrics(exp.features[mask], gestures[mask], prefix=prefix))


def _baseline_metrics(exp: Experiment, cfg: RunConfig, metrics: dict, undefined: dict, tables: dict) -> None:
    b = cfg.baseline
    keys = [f"baseline_silhouette_{s}" for s in ("train", "test")]
    if not b.enabled:
        for key in keys + ["baseline_accuracy_test", "baseline_accuracy_people"]:
            metrics[key] = None
            undefined[key] = "baseline disabled (baseline=none)"
        return
    clf = exp.classifier
    classes = list(clf.classes_)
    meta = exp.meta
    truth = meta["gesture"].to_numpy()
    class_index = {c: i for i, c in enumerate(classes)}
    y_idx = np.array([class_index[g] for g in truth])
    n_voters = exp.decision["components"].shape[1]
    train = exp.mask("train")
    points_train = clf.points(exp.normalised[train])
    km = KMeansBaseline(clf.n_components_, seed=b.seed, mapping=clf.mapping).fit(
        points_train, np.repeat(y_idx[train], n_voters), len(classes)
    )
    vectors = exp.normalised.reshape(len(meta), -1)  # one vector per video
    svm = fit_svm(vectors[train], truth[train], kernel=b.svm_kernel, C=b.svm_c)
    reference = fit_reference(vectors[train], truth[train], kind=b.reference, seed=b.seed)
    for split in SPLITS:
        mask = exp.mask(split)
        if not mask.any():
            for key in (f"baseline_silhouette_{split}", f"baseline_accuracy_{split}"):
                metrics[key] = None
                undefined[key] = f"no videos in split '{split}'"
            continue
        points = clf.points(exp.normalised[mask])
        if split != "people" or cfg.metrics.people_silhouette:
            score, reason = km.silhouette(points, metric=cfg.metrics.silhouette_metric)
            metrics[f"baseline_silhouette_{split}"] = score
            if reason:
                undefined[f"baseline_silhouette_{split}"] = f"{split}: {reason}"
        clusters = km.clusters(points)
        agree = cluster_agreement(np.repeat(truth[mask], n_voters), clusters)
        metrics[f"baseline_ari_{split}"] = agree["ari"]
        metrics[f"baseline_nmi_{split}"] = agree["nmi"]
        km_pred = np.asarray(classes, dtype=object)[km.predict_videos(points, n_voters)]
        for name, pred in (
            ("baseline_kmeans", km_pred),
            ("baseline", svm.predict(vectors[mask])),
            ("reference", reference.predict(vectors[mask])),
        ):
            acc = accuracy_with_interval(truth[mask], pred)
            metrics[f"{name}_accuracy_{split}"] = acc["accuracy"]
            metrics[f"{name}_accuracy_{split}_ci_low"] = acc["ci_low"]
            metrics[f"{name}_accuracy_{split}_ci_high"] = acc["ci_high"]
            tables["confusion"][f"{name}_{split}"] = confusion(truth[mask], pred, [str(c) for c in classes])


def _recognition_time(exp: Experiment, repeats: int) -> float | None:
    """Seconds per clip to go from landmarks to a gesture: features, normalisation, vote."""
    data = exp.loaded.data
    mask = exp.mask("test") if exp.mask("test").any() else exp.mask("people")
    if not mask.any():
        return None
    clips = data.landmarks[mask]
    clf, norm, fx = exp.classifier, exp.normaliser, exp.extractor
    total = best_time(lambda: clf.predict(norm.transform(fx.transform(clips))), repeats=repeats)
    return total / len(clips)


def _table2(exp: Experiment, n: int) -> list[dict[str, Any]]:
    """The paper's Table II for a few test videos: per-landmark class probabilities and votes."""
    clf = exp.classifier
    meta = exp.meta
    test = np.flatnonzero(exp.mask("test"))
    if not len(test):
        return []
    chosen = []
    for g in clf.classes_:  # one video per gesture first, then fill up
        hits = [i for i in test if meta["gesture"].iloc[i] == g and i not in chosen]
        if hits:
            chosen.append(hits[0])
    chosen += [i for i in test if i not in chosen]
    chosen = sorted(chosen[:n])
    class_prob = np.exp(clf.class_log_resp(exp.normalised[chosen]))
    counts = exp.decision["counts"][chosen]
    votes = clf.mapping_[exp.decision["components"][chosen]]
    classes = [str(c) for c in clf.classes_]
    out = []
    for row, i in enumerate(chosen):
        landmarks = []
        for l in range(class_prob.shape[1]):
            name = LANDMARK_NAMES[l] if class_prob.shape[1] == len(LANDMARK_NAMES) else "video"
            landmarks.append(
                {
                    "landmark": name,
                    "p": {c: float(p) for c, p in zip(classes, class_prob[row, l])},
                    "vote": classes[votes[row, l]] if votes[row, l] >= 0 else None,
                }
            )
        out.append(
            {
                "video_id": str(meta["video_id"].iloc[i]),
                "gesture": str(meta["gesture"].iloc[i]),
                "predicted": str(exp.predicted[i]),
                "votes": {c: int(v) for c, v in zip(classes, counts[row])},
                "landmarks": landmarks,
            }
        )
    return out


def _lopo(exp: Experiment, cfg: RunConfig, metrics: dict, undefined: dict) -> list[dict]:
    folds, lopo_metrics, lopo_undefined = leave_one_person_out(
        exp.features, exp.meta, lambda: build_classifier(cfg, len(cfg.data.gestures)),
        splits=cfg.eval.splits, normalise=cfg.features.normalise.value,
        silhouette_metric=cfg.metrics.silhouette_metric,
    )
    metrics.update(lopo_metrics)
    undefined.update(lopo_undefined)
    return folds


def _evaluation_stage(exp: Experiment, cfg: RunConfig, cache: StageCache) -> tuple[dict, dict, dict, list]:
    """The deterministic, expensive part of evaluation (silhouettes, baselines, folds), cached
    under the model's key + everything else it reads."""
    def compute():
        metrics: dict[str, Any] = {}
        undefined: dict[str, str] = {}
        tables: dict[str, Any] = {"confusion": {}, "per_class": {}}
        t = exp.timings
        with timed(t, "metrics"):
            _split_metrics(exp, metrics, undefined, tables, cfg.metrics.silhouette_metric,
                           cfg.metrics.people_silhouette)
        with timed(t, "baselines"):
            _baseline_metrics(exp, cfg, metrics, undefined, tables)
        lopo: list[dict] = []
        if cfg.eval.mode == EvalMode.lopo:
            with timed(t, "lopo"):
                lopo = _lopo(exp, cfg, metrics, undefined)
        return metrics, undefined, tables, lopo

    names = ("metrics", "undefined", "tables", "lopo")
    conf = {
        "voting": as_plain(cfg.voting), "metrics": as_plain(cfg.metrics),
        "baseline": as_plain(cfg.baseline), "eval": as_plain(cfg.eval),
    }
    return cached_stage(
        cache, "evaluation", config=conf, inputs={"model": exp.cache["model"]["key"]}, compute=compute,
        save=lambda value: CacheEntry(data=dict(zip(names, value))),
        load=lambda entry: tuple(entry.data[n] for n in names), record=exp.cache,
    )


def judge(cfg: RunConfig, metrics: list[dict[str, Any]], undefined: list[dict[str, str]]) -> list[dict[str, Any]]:
    """Verdict of every claim of ``cfg.paper`` over replicates (one metrics dict per replicate)."""
    return judge_claims(
        [as_plain(c) for c in cfg.paper.claims], metrics, undefined=undefined,
        calibrated=cfg.data.calibrated_claims, data_source=cfg.data.source.value,
        min_replicates=cfg.paper.min_replicates,
    )


def replicate_metrics(exp: Experiment, cfg: RunConfig, cache: StageCache | None = None) -> tuple[dict, dict]:
    """The deterministic metrics of one replicate (no timings, no probe, no tables): what a
    seed adds to the distribution the claims are judged on."""
    metrics, undefined, _, _ = _evaluation_stage(exp, cfg, cache if cache is not None else StageCache(enabled=False))
    metrics = {**metrics, **{k: v for k, v in exp.loaded.metrics.items() if k not in TIMING_METRICS}}
    return metrics, dict(undefined)


def evaluate(exp: Experiment, cfg: RunConfig, cache: StageCache | None = None, *,
             extra_metrics: dict[str, Any] | None = None, extensions: Extensions | None = None) -> dict[str, Any]:
    """Every metric, table and claim verdict of a fitted experiment (the results dict).

    ``extra_metrics`` (e.g. the robot stage's ``task_success_rate``) join the metrics before
    the claims are judged, so claims on them get a verdict. ``extensions`` provide the
    detection probe that ``video.detection_probe`` asks for (:mod:`repro.run.extensions`)."""
    cache = cache if cache is not None else StageCache(enabled=False)
    metrics, undefined, tables, lopo = _evaluation_stage(exp, cfg, cache)
    metrics, undefined = dict(metrics), dict(undefined)
    per_clip = _recognition_time(exp, cfg.metrics.timing_repeats)
    metrics["recognition_time_s_per_clip"] = per_clip
    metrics["recognition_time_s_per_frame"] = None if per_clip is None else per_clip / exp.loaded.data.n_frames
    metrics.update(exp.loaded.metrics)
    metrics.update(extra_metrics or {})
    if cfg.video.detection_probe and "detection_time_s_per_frame" not in metrics:
        extensions = extensions or Extensions()
        extensions.check(cfg)
        with timed(exp.timings, "detection_probe"):
            probe, reason = extensions.stage("detection_probe").run(cfg.video)
        metrics.update(probe)
        if reason:
            undefined["detection_time_s_per_frame"] = reason
            log.warning("[detection_probe] %s", reason)
    for key, value in list(metrics.items()):
        if isinstance(value, (float, np.floating)) and not np.isfinite(value):
            raise ConfigError(f"metric '{key}' is {value}; refusing to write a non-finite result")
    clf = exp.classifier
    claims = judge(cfg, [metrics], [undefined])
    meta = exp.meta
    predictions = [
        {
            "video_id": str(v), "person_id": str(p), "split": str(s), "gesture": str(g), "predicted": str(pr),
            "votes": {str(c): int(n) for c, n in zip(clf.classes_, counts)},
        }
        for v, p, s, g, pr, counts in zip(
            meta["video_id"], meta["person_id"], meta["split"], meta["gesture"], exp.predicted, exp.decision["counts"]
        )
    ]
    return {
        "metrics": metrics,
        "undefined": undefined,
        "claims": claims,
        "mapping": {str(k): (str(clf.classes_[c]) if c >= 0 else None) for k, c in enumerate(clf.mapping_)},
        "contingency": clf.contingency_.tolist(),
        "classes": [str(c) for c in clf.classes_],
        "confusion": tables["confusion"],
        "per_class": tables["per_class"],
        "table2": _table2(exp, cfg.metrics.table2_videos),
        "em_trace": clf.log_likelihood_trace_.tolist(),
        # final mean log-likelihood of every EM start (the best is kept: interpretation em_restarts)
        "em_starts": [float(v) for v in clf.start_log_likelihoods_],
        "predictions": predictions,
        # a cached dataset carries its hash (recomputing it would cost a third of a cached run)
        "dataset_sha256": exp.cache["data"].get("sha256") or exp.loaded.data.sha256(),
        "warnings": list(exp.loaded.warnings),
        "lopo": lopo,
        "cache": exp.cache,
    }
