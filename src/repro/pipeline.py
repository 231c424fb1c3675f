"""The paper's recognition experiment, stage by stage, from a :class:`~repro.config.RunConfig`.

data -> features -> normalisation -> GMM (fit on train) -> mapping -> voting -> metrics ->
baselines -> claims -> files. Everything a later tool needs is written once, to the run
directory; ``results.json`` is written last and atomically, so its presence means the run
completed (a failed run leaves no results.json).

The files of a run directory, what resume copies and what the report reads are listed once,
in :mod:`repro.manifest`.

With a :class:`~repro.cache.StageCache`, each stage (data, features, model, evaluation) is
looked up by its content key before it is computed; results.json ``cache`` records the key of
every stage and whether it was a hit. Timing metrics are always measured afresh.
"""
from __future__ import annotations

import logging
import os
import platform
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from repro import __version__
from repro.baselines import KMeansBaseline, fit_reference, fit_svm
from repro.claims import evaluate_claims
from repro.cache import CacheEntry, StageCache, digest, file_sha256
from repro.config import RUN_KEY_EXCLUDE, DataSource, EvalMode, RunConfig, as_plain
from repro.data.schema import LANDMARK_NAMES, SPLITS
from repro.datasets import LoadedData, load_landmarks
from repro.errors import ConfigError
from repro.features import PointNormaliser, VarianceFeatures, feature_names
from repro.metrics import (
    accuracy_with_interval,
    best_time,
    cluster_agreement,
    confusion,
    per_class_scores,
    silhouette,
)
from repro.manifest import FEATURES_FILE, RunProducts, write_run
from repro.model.classifier import GestureGMMClassifier

__all__ = ["run_pipeline", "TIMING_METRICS", "Experiment", "fit_experiment", "run_key"]

log = logging.getLogger("repro.pipeline")

TIMING_METRICS = (
    "recognition_time_s_per_clip", "recognition_time_s_per_frame", "detection_time_s_per_frame",
    "detection_time_s_per_frame_median", "detection_probe_frames", "detection_probe_hand_fraction",
    "robot_seconds_per_episode",
)
"""Measurements of the machine -- wall-clock times and the detection probe (which needs the
MediaPipe environment): they vary between runs and machines; every other metric is
bit-identical for the same config and seed."""

_VERSIONED = ("numpy", "scipy", "scikit-learn", "pandas", "hydra-core", "omegaconf", "mlflow", "robosuite", "mujoco")


_versions: dict[str, str] = {}


def package_versions() -> dict[str, str]:
    # Memoised: reading nine packages' metadata costs ~13 ms, a fifth of a cached run, and
    # installed versions do not change while a process runs.
    if not _versions:
        _versions.update({"repro": __version__, "python": platform.python_version()})
        for name in _VERSIONED:
            try:
                _versions[name] = metadata.version(name)
            except metadata.PackageNotFoundError:
                _versions[name] = "not installed"
    return dict(_versions)


@dataclass
class Experiment:
    """A fitted experiment: data, features, normaliser, classifier and their per-video decisions."""

    loaded: LoadedData
    features: np.ndarray  # (n_videos, 21, d) raw features
    normalised: np.ndarray  # (n_videos, 21, d) what the GMM sees
    extractor: VarianceFeatures
    normaliser: PointNormaliser
    classifier: GestureGMMClassifier
    decision: dict[str, np.ndarray]
    timings: dict[str, float]
    cache: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per stage: ``key`` (None: not cacheable) and ``hit``."""

    @property
    def meta(self) -> pd.DataFrame:
        return self.loaded.data.meta

    def mask(self, split: str) -> np.ndarray:
        return self.meta["split"].to_numpy() == split

    @property
    def predicted(self) -> np.ndarray:
        return self.classifier.classes_[self.decision["predicted"]]


def _classifier(cfg: RunConfig, n_gestures: int) -> GestureGMMClassifier:
    m = cfg.model
    return GestureGMMClassifier(
        n_components=m.n_components if m.n_components is not None else n_gestures,
        backend=m.backend.value,
        covariance_type=m.covariance_type.value,
        reg_covar=m.reg_covar,
        tol=m.tol,
        max_iter=m.max_iter,
        n_init=m.n_init,
        init_params=m.init.value,
        random_state=m.seed,
        granularity=m.granularity.value,
        mapping=m.mapping.value,
        voting=cfg.voting.rule.value,
    )


def _timed(timings: dict, stage: str):
    class _T:
        def __enter__(self):
            self.t = time.perf_counter()

        def __exit__(self, *exc):
            timings[stage] = time.perf_counter() - self.t
            if exc[0] is None:
                log.info("[%s] done in %.2f s", stage, timings[stage])

    return _T()


def _input_sha256(cfg: RunConfig) -> str | None:
    """Content hash of the file a run reads, or None (synthetic data, or no readable file --
    then the data stage raises its own clear error)."""
    if cfg.data.source == DataSource.landmarks and cfg.data.path and os.path.isfile(cfg.data.path):
        return file_sha256(cfg.data.path)
    return None


def run_key(cfg: RunConfig) -> str:
    """Hash of everything that decides a run's results: the config (minus tracking, cache and
    sweep settings), the input file's content and the code version of the whole package.
    Resume skips a job whose run key already has complete results."""
    from repro.cache import code_version

    plain = {k: v for k, v in as_plain(cfg).items() if k not in RUN_KEY_EXCLUDE}
    return digest("run", code_version("run"), plain, _input_sha256(cfg))


def _data_stage(cfg: RunConfig, cache: StageCache, record: dict) -> LoadedData:
    # Only sources whose identity is config + file content are cached (a video backend's
    # detection timings, say, must be measured each time).
    if cfg.data.source not in (DataSource.synthetic, DataSource.landmarks):
        record["data"] = {"key": None, "hit": False}
        return load_landmarks(cfg.data, seed=cfg.seed, video=cfg.video)
    sha = _input_sha256(cfg)
    if cfg.data.source == DataSource.landmarks and sha is None:
        record["data"] = {"key": None, "hit": False}
        return load_landmarks(cfg.data, seed=cfg.seed, video=cfg.video)  # raises the missing-file error
    # workers: the data do not depend on it; calibrated_claims: a label, not data
    conf = {k: v for k, v in as_plain(cfg.data).items() if k not in ("calibrated_claims", "workers")}
    key = cache.key("data", {"data": conf, "seed": cfg.seed}, {"file": sha} if sha else {})
    entry = cache.load("data", key)
    if entry is not None:
        from repro.data.table import LandmarkSet

        d = entry.data
        loaded = LoadedData(
            LandmarkSet(entry.arrays["landmarks"], entry.frames["meta"], fps=d["fps"], source=d["source"]),
            list(d["warnings"]), dict(d["metrics"]),
        )
    else:
        loaded = load_landmarks(cfg.data, seed=cfg.seed, video=cfg.video)
        data = loaded.data
        cache.store("data", key, CacheEntry(
            arrays={"landmarks": data.landmarks}, frames={"meta": data.meta},
            data={"fps": data.fps, "source": data.source, "warnings": loaded.warnings,
                  "metrics": loaded.metrics, "sha256": data.sha256()},
        ), describe={"seed": cfg.seed, "source": cfg.data.source.value})
    record["data"] = {"key": key, "hit": entry is not None,
                      "sha256": entry.data["sha256"] if entry is not None else None}
    return loaded


def _features_stage(cfg, extractor, data, train, cache: StageCache, record: dict):
    data_key = record.get("data", {}).get("key")
    key = cache.key("features", as_plain(cfg.features), {"data": data_key}) if data_key else None
    entry = cache.load("features", key) if key else None
    if entry is not None:
        normaliser = PointNormaliser(entry.data["method"], eps=entry.data["eps"])
        normaliser.center_ = entry.arrays["center"]
        normaliser.scale_ = entry.arrays["scale"]
        features, normalised = entry.arrays["features"], entry.arrays["normalised"]
    else:
        meta = data.meta
        features = extractor.transform(data.landmarks, video_ids=list(meta["video_id"]), source=data.source)
        normaliser = PointNormaliser(cfg.features.normalise.value).fit(features[train])
        normalised = normaliser.transform(features)
        if key:
            cache.store("features", key, CacheEntry(
                arrays={"features": features, "normalised": normalised,
                        "center": normaliser.center_, "scale": normaliser.scale_},
                data={"method": normaliser.method, "eps": normaliser.eps},
            ))
    record["features"] = {"key": key, "hit": entry is not None}
    return features, normalised, normaliser


def _model_stage(cfg, normalised, labels, cache: StageCache, record: dict) -> GestureGMMClassifier:
    clf = _classifier(cfg, len(cfg.data.gestures))
    features_key = record.get("features", {}).get("key")
    # The voting rule only acts after the fit, so it is not part of the model's key.
    conf = {"model": as_plain(cfg.model), "n_gestures": len(cfg.data.gestures)}
    key = cache.key("model", conf, {"features": features_key}) if features_key else None
    entry = cache.load("model", key) if key else None
    if entry is not None:
        clf = GestureGMMClassifier.from_dict(entry.data)
        # from_dict recomputes the precision factors exactly as the fit does (same values and
        # memory layout), so a cached model decides bit-identically to a fresh one.
        clf.set_params(voting=cfg.voting.rule.value)
    else:
        clf.fit(normalised, labels)
        if key:
            cache.store("model", key, CacheEntry(data=clf.to_dict()))
    record["model"] = {"key": key, "hit": entry is not None}
    return clf


def fit_experiment(cfg: RunConfig, loaded: LoadedData | None = None, cache: StageCache | None = None) -> Experiment:
    """Load (or take) the data, extract and normalise features, fit the GMM and decide every video.

    ``cache`` (optional) serves and stores the data, features and model stages by content key.
    """
    timings: dict[str, float] = {}
    record: dict[str, dict[str, Any]] = {}
    cache = cache if cache is not None else StageCache(enabled=False)
    if cfg.model.n_components is not None and cfg.model.n_components < 1:
        raise ConfigError(f"model.n_components must be >= 1 or null, got {cfg.model.n_components}")
    with _timed(timings, "data"):
        if loaded is None:
            loaded = _data_stage(cfg, cache, record)
        else:
            record["data"] = {"key": None, "hit": False}
    data = loaded.data
    log.info("[data] %d videos x %d frames from %s", data.n_videos, data.n_frames, data.source)
    meta = data.meta
    train = meta["split"].to_numpy() == "train"
    f = cfg.features
    extractor = VarianceFeatures(
        f.kind.value, z_reference=f.z_reference.value, min_valid_frames=f.min_valid_frames,
        fps=data.fps, n_segments=f.temporal_segments,
    )
    with _timed(timings, "features"):
        features, normalised, normaliser = _features_stage(cfg, extractor, data, train, cache, record)
    with _timed(timings, "model"):
        clf = _model_stage(cfg, normalised[train], meta["gesture"].to_numpy()[train], cache, record)
    log.info(
        "[model] %s EM, K=%d, %s covariance: %d iterations, converged=%s, mean log-likelihood %.4f%s",
        clf.backend, clf.n_components_, clf.covariance_type, clf.n_iter_, clf.converged_, clf.lower_bound_,
        " (cached)" if record["model"]["hit"] else "",
    )
    with _timed(timings, "voting"):
        decision = clf.decide(normalised)
    return Experiment(loaded, features, normalised, extractor, normaliser, clf, decision, timings, record)


# --------------------------------------------------------------------------- metrics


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
    from repro.crossval import leave_one_person_out

    folds, lopo_metrics, lopo_undefined = leave_one_person_out(
        exp.features, exp.meta, lambda: _classifier(cfg, len(cfg.data.gestures)),
        splits=cfg.eval.splits, normalise=cfg.features.normalise.value,
        silhouette_metric=cfg.metrics.silhouette_metric,
    )
    metrics.update(lopo_metrics)
    undefined.update(lopo_undefined)
    return folds


def _evaluation_stage(exp: Experiment, cfg: RunConfig, cache: StageCache) -> tuple[dict, dict, dict, list]:
    """The deterministic, expensive part of evaluation (silhouettes, baselines, folds), cached
    under the model's key + everything else it reads."""
    model_key = exp.cache.get("model", {}).get("key")
    conf = {
        "voting": as_plain(cfg.voting), "metrics": as_plain(cfg.metrics),
        "baseline": as_plain(cfg.baseline), "eval": as_plain(cfg.eval),
    }
    key = cache.key("evaluation", conf, {"model": model_key}) if model_key else None
    entry = cache.load("evaluation", key) if key else None
    if entry is not None:
        d = entry.data
        exp.cache["evaluation"] = {"key": key, "hit": True}
        return d["metrics"], d["undefined"], d["tables"], d["lopo"]
    metrics: dict[str, Any] = {}
    undefined: dict[str, str] = {}
    tables: dict[str, Any] = {"confusion": {}, "per_class": {}}
    t = exp.timings
    with _timed(t, "metrics"):
        _split_metrics(exp, metrics, undefined, tables, cfg.metrics.silhouette_metric, cfg.metrics.people_silhouette)
    with _timed(t, "baselines"):
        _baseline_metrics(exp, cfg, metrics, undefined, tables)
    lopo: list[dict] = []
    if cfg.eval.mode == EvalMode.lopo:
        with _timed(t, "lopo"):
            lopo = _lopo(exp, cfg, metrics, undefined)
    if key:
        cache.store("evaluation", key, CacheEntry(
            data={"metrics": metrics, "undefined": undefined, "tables": tables, "lopo": lopo}))
    exp.cache["evaluation"] = {"key": key, "hit": False}
    return metrics, undefined, tables, lopo


def evaluate(exp: Experiment, cfg: RunConfig, cache: StageCache | None = None) -> dict[str, Any]:
    """Every metric, table and claim verdict of a fitted experiment (the results dict)."""
    cache = cache if cache is not None else StageCache(enabled=False)
    metrics, undefined, tables, lopo = _evaluation_stage(exp, cfg, cache)
    metrics, undefined = dict(metrics), dict(undefined)
    per_clip = _recognition_time(exp, cfg.metrics.timing_repeats)
    metrics["recognition_time_s_per_clip"] = per_clip
    metrics["recognition_time_s_per_frame"] = None if per_clip is None else per_clip / exp.loaded.data.n_frames
    metrics.update(exp.loaded.metrics)
    if cfg.video.detection_probe and "detection_time_s_per_frame" not in metrics:
        from repro.video.probe import measure_detection

        with _timed(exp.timings, "detection_probe"):
            probe, reason = measure_detection(cfg.video)
        metrics.update(probe)
        if reason:
            undefined["detection_time_s_per_frame"] = reason
            log.warning("[detection_probe] %s", reason)
    for key, value in list(metrics.items()):
        if isinstance(value, (float, np.floating)) and not np.isfinite(value):
            raise ConfigError(f"metric '{key}' is {value}; refusing to write a non-finite result")
    clf = exp.classifier
    claims = evaluate_claims(
        [as_plain(c) for c in cfg.paper.claims], metrics, undefined=undefined,
        calibrated=cfg.data.calibrated_claims,
    )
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
        "predictions": predictions,
        # a cached dataset carries its hash (recomputing it would cost a third of a cached run)
        "dataset_sha256": exp.cache.get("data", {}).get("sha256") or exp.loaded.data.sha256(),
        "warnings": list(exp.loaded.warnings),
        "lopo": lopo,
        "cache": exp.cache,
    }


# --------------------------------------------------------------------------- files


def _features_frame(exp: Experiment, n_segments: int) -> pd.DataFrame:
    meta = exp.meta
    n, L, d = exp.normalised.shape
    names = feature_names(exp.extractor.kind, n_segments)
    assert len(names) == d, (names, d)
    rows = np.repeat(np.arange(n), L)
    frame = {
        "video_id": meta["video_id"].to_numpy()[rows],
        "split": meta["split"].to_numpy()[rows],
        "gesture": meta["gesture"].to_numpy()[rows],
        "landmark": np.tile(np.arange(L), n),
    }
    flat = exp.normalised.reshape(n * L, d)
    for j, name in enumerate(names):
        frame[name] = flat[:, j]
    components = exp.decision["components"]
    frame["component"] = (
        components.reshape(-1) if components.shape[1] == L else np.repeat(components[:, 0], L)
    )
    frame["predicted"] = exp.predicted[rows]
    return pd.DataFrame(frame)


def _cached_text(cache: StageCache | None, exp: Experiment, name: str, make) -> str:
    """A deterministic output file's text, from the cache when the evaluation it derives from
    was cached (formatting 6,000 rows of floats is a third of a cached run)."""
    eval_key = exp.cache.get("evaluation", {}).get("key")
    if cache is None or not eval_key:
        return make()
    key = cache.key("outputs", name, {"evaluation": eval_key})
    entry = cache.load("outputs", key)
    if entry is not None:
        return entry.data["text"]
    text = make()
    cache.store("outputs", key, CacheEntry(data={"text": text}))
    return text


def write_outputs(exp: Experiment, results: dict, cfg: RunConfig, out_dir: Path,
                  cache: StageCache | None = None, silhouette_samples: pd.DataFrame | None = None) -> None:
    """Write the run directory (every file of :data:`repro.manifest.RUN_FILES`; results.json
    last, so it marks a complete run)."""
    features_text = _cached_text(cache, exp, FEATURES_FILE, lambda: _features_frame(
        exp, cfg.features.temporal_segments).to_csv(index=False, lineterminator="\n"))
    model = {"classifier": exp.classifier.to_dict(), "normaliser": exp.normaliser.to_dict(),
             "features": exp.extractor.get_params()}
    write_run(RunProducts(results, features_text, model, silhouette_samples), out_dir)


ROBOT_SPLITS = ("test", "people")
"""Splits whose recognised gestures ``robot.enabled=true`` executes (the paper's test videos and
its 50-person real-time test; training videos are not commands)."""


def robot_stage(exp: Experiment, results: dict[str, Any], cfg: RunConfig) -> None:
    """Execute each test/people video's recognised gesture as a simulated Kinova3 task.

    Adds ``task_success_rate`` (intended task achieved; a misrecognised gesture is a failure),
    its per-split and Wilson-interval variants to ``results["metrics"]`` and the per-video table
    (true gesture, predicted, task executed, success) as ``results["robot_videos"]``.
    """
    from repro.robot.validation import PREDICTION_COLUMNS, execute_predictions

    preds = pd.DataFrame(results["predictions"], columns=list(PREDICTION_COLUMNS))
    preds = preds[preds["split"].isin(ROBOT_SPLITS)]
    with _timed(exp.timings, "robot"):
        robot = execute_predictions(preds, cfg.robot, seed=cfg.seed)
    results["metrics"].update(robot["metrics"])
    results["robot_videos"] = robot["videos"]


def _notes_stage(exp: Experiment, cfg: RunConfig, metrics: dict, cache: StageCache | None):
    """Reviewer notes (two extra fits on the same landmarks), cached under the data key and
    the whole run config: they depend on every stage, and on nothing that is timed."""
    from repro.notes import reviewer_notes

    data_key = exp.cache.get("data", {}).get("key")
    key = None
    if cache is not None and data_key:
        plain = {k: v for k, v in as_plain(cfg).items() if k not in RUN_KEY_EXCLUDE}
        key = cache.key("notes", plain, {"data": data_key})
        entry = cache.load("notes", key)
        if entry is not None:
            exp.cache["notes"] = {"key": key, "hit": True}
            return entry.data["notes"], entry.frames.get("samples")
    notes, samples = reviewer_notes(exp, cfg, metrics)
    if key:
        cache.store("notes", key, CacheEntry(data={"notes": notes},
                                             frames={"samples": samples} if samples is not None else {}))
    exp.cache["notes"] = {"key": key, "hit": False}
    return notes, samples


def run_pipeline(cfg: RunConfig, out_dir: str | os.PathLike, *, cache: StageCache | None = None) -> dict[str, Any]:
    """Run the whole experiment and write its files to ``out_dir``; return the results dict.

    Parameters
    ----------
    cfg : RunConfig
    out_dir : path-like
    cache : StageCache, optional
        Stage cache to read and fill; ``None`` computes every stage.
    """
    out_dir = Path(out_dir)
    exp = fit_experiment(cfg, cache=cache)
    results = evaluate(exp, cfg, cache=cache)
    results["run_key"] = run_key(cfg)
    if cfg.robot.enabled:
        robot_stage(exp, results, cfg)
    samples = None
    if cfg.notes.enabled:
        with _timed(exp.timings, "notes"):
            results["reviewer_notes"], samples = _notes_stage(exp, cfg, results["metrics"], cache)
    else:
        results["reviewer_notes"] = {"enabled": False, "reason": "notes.enabled=false"}
    from repro.provenance import run_provenance

    results["provenance"] = run_provenance("run")
    results["config"] = as_plain(cfg)
    results["versions"] = package_versions()
    results["timings"] = {k: round(v, 4) for k, v in exp.timings.items()}
    write_outputs(exp, results, cfg, out_dir, cache=cache, silhouette_samples=samples)
    m = results["metrics"]
    verdicts = [c["verdict"] for c in results["claims"]]
    log.info(
        "silhouette train %s / test %s (baseline %s / %s); accuracy test %s, people %s; claims: %d reproduced, "
        "%d not reproduced, %d not applicable",
        _short(m.get("silhouette_train")), _short(m.get("silhouette_test")),
        _short(m.get("baseline_silhouette_train")), _short(m.get("baseline_silhouette_test")),
        _short(m.get("accuracy_test")), _short(m.get("accuracy_people")),
        verdicts.count("reproduced"), verdicts.count("not reproduced"), verdicts.count("not applicable"),
    )
    log.info("results in %s", out_dir)
    return results


def _short(v) -> str:
    return "-" if v is None else f"{v:.4f}"
