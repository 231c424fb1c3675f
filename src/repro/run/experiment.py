"""The fitted experiment: data -> features -> normalisation -> GMM (fit on train) -> decisions.

With a :class:`~repro.store.cache.StageCache`, the data, features and model stages are looked up by
their content key before they are computed (:func:`repro.run.stages.cached_stage`); the
experiment's ``cache`` records each stage's key and whether it was a hit.
"""
from __future__ import annotations

import logging
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from repro.store.cache import CacheEntry, StageCache, code_version, digest, file_sha256
from repro.config import RUN_KEY_EXCLUDE, RunConfig, as_plain
from repro.data.table import LandmarkSet
from repro.data.load import CORE_SOURCES, LoadedData, load_landmarks, source_of
from repro.errors import ConfigError, io_operation
from repro.run.extensions import Extensions
from repro.features import PointNormaliser, VarianceFeatures
from repro.model.classifier import GestureGMMClassifier
from repro.run.stages import cached_stage, timed

__all__ = ["Experiment", "fit_experiment", "build_classifier", "run_key", "TIMING_METRICS"]

log = logging.getLogger("repro.run.pipeline")

TIMING_METRICS = (
    "recognition_time_s_per_clip", "recognition_time_s_per_frame", "detection_time_s_per_frame",
    "detection_time_s_per_frame_median", "detection_probe_frames", "detection_probe_hand_fraction",
    "robot_seconds_per_episode",
)
"""Measurements of the machine -- wall-clock times and the detection probe (which needs the
MediaPipe environment): they vary between runs and machines; every other metric is
bit-identical for the same config and seed."""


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


def build_classifier(cfg: RunConfig, n_gestures: int) -> GestureGMMClassifier:
    """The unfitted classifier of a run: ``model.*`` are the estimator's own parameter names,
    K is the number of gestures unless ``model.n_components`` says otherwise."""
    params = as_plain(cfg.model)
    if params["n_components"] is None:
        params["n_components"] = n_gestures
    return GestureGMMClassifier(**params, voting=cfg.voting.rule.value)


def _input_sha256(cfg: RunConfig, extensions: Extensions | None = None) -> str | None:
    """Content hash of the file a run reads, or None (a source without an input file, or no
    readable file -- then the data stage raises its own clear error)."""
    source = (extensions or Extensions()).sources.get(cfg.data.source.value) or CORE_SOURCES.get(cfg.data.source.value)
    if source is not None and source.input_file and cfg.data.path and os.path.isfile(cfg.data.path):
        with io_operation("read the input table (to hash it)", cfg.data.path):
            return file_sha256(cfg.data.path)
    return None


def run_key(cfg: RunConfig, extensions: Extensions | None = None) -> str:
    """Hash of everything that decides a run's results: the config (minus tracking, cache and
    sweep settings), the input file's content and the code version of the whole package.
    Resume skips a job whose run key already has complete results."""
    plain = {k: v for k, v in as_plain(cfg).items() if k not in RUN_KEY_EXCLUDE}
    return digest("run", code_version(), plain, _input_sha256(cfg, extensions))


# --------------------------------------------------------------------------- stages


def _data_stage(cfg: RunConfig, cache: StageCache, record: dict, extensions: Extensions | None) -> LoadedData:
    source = source_of(cfg.data.source.value, extensions)

    def load() -> LoadedData:
        sections = {name: getattr(cfg, name) for name in source.sections}
        return load_landmarks(cfg.data, seed=cfg.seed, sections=sections, extensions=extensions)

    sha = _input_sha256(cfg, extensions)
    cached_sha: dict[str, str] = {}
    # Only sources whose identity is config + file content are cached (a video backend's
    # detection timings, say, must be measured each time); an input file that cannot be
    # read is not cached either, so loading it raises its own missing-file error.
    cacheable = source.cacheable and (sha is not None or not source.input_file)
    # workers: the data do not depend on it; calibrated_claims: a label, not data
    conf = {k: v for k, v in as_plain(cfg.data).items() if k not in ("calibrated_claims", "workers")}
    loaded = cached_stage(
        cache if cacheable else None, "data",
        config={"data": conf, "seed": cfg.seed}, inputs={"file": sha} if sha else {},
        compute=load, record=record, describe={"seed": cfg.seed, "source": cfg.data.source.value},
        save=lambda d: CacheEntry(
            arrays={"landmarks": d.data.landmarks}, frames={"meta": d.data.meta},
            data={"fps": d.data.fps, "source": d.data.source, "warnings": d.warnings,
                  "metrics": d.metrics, "sha256": d.data.sha256()}),
        load=lambda e: _loaded_from_entry(e, cached_sha),
    )
    # a cached dataset carries its hash (recomputing it would cost a third of a cached run)
    record["data"]["sha256"] = cached_sha.get("sha256")
    return loaded


def _loaded_from_entry(entry: CacheEntry, cached_sha: dict) -> LoadedData:
    d = entry.data
    cached_sha["sha256"] = d["sha256"]
    return LoadedData(
        LandmarkSet(entry.arrays["landmarks"], entry.frames["meta"], fps=d["fps"], source=d["source"]),
        list(d["warnings"]), dict(d["metrics"]),
    )


def _features_stage(cfg: RunConfig, extractor: VarianceFeatures, data: LandmarkSet, train: np.ndarray,
                    cache: StageCache, record: dict) -> tuple[np.ndarray, np.ndarray, PointNormaliser]:
    def compute():
        features = extractor.transform(data.landmarks, video_ids=list(data.meta["video_id"]), source=data.source)
        normaliser = PointNormaliser(cfg.features.normalise.value).fit(features[train])
        return features, normaliser.transform(features), normaliser

    def load(entry: CacheEntry):
        normaliser = PointNormaliser(entry.data["method"], eps=entry.data["eps"])
        normaliser.center_ = entry.arrays["center"]
        normaliser.scale_ = entry.arrays["scale"]
        return entry.arrays["features"], entry.arrays["normalised"], normaliser

    def save(value) -> CacheEntry:
        features, normalised, normaliser = value
        return CacheEntry(
            arrays={"features": features, "normalised": normalised,
                    "center": normaliser.center_, "scale": normaliser.scale_},
            data={"method": normaliser.method, "eps": normaliser.eps},
        )

    return cached_stage(cache, "features", config=as_plain(cfg.features),
                        inputs={"data": record["data"]["key"]}, compute=compute, save=save, load=load,
                        record=record)


def _model_stage(cfg: RunConfig, normalised: np.ndarray, labels: np.ndarray, cache: StageCache,
                 record: dict) -> GestureGMMClassifier:
    def load(entry: CacheEntry) -> GestureGMMClassifier:
        # from_dict recomputes the precision factors exactly as the fit does (same values and
        # memory layout), so a cached model decides bit-identically to a fresh one.
        return GestureGMMClassifier.from_dict(entry.data).set_params(voting=cfg.voting.rule.value)

    n_gestures = len(cfg.data.gestures)
    # The voting rule only acts after the fit, so it is not part of the model's key.
    return cached_stage(
        cache, "model", config={"model": as_plain(cfg.model), "n_gestures": n_gestures},
        inputs={"features": record["features"]["key"]},
        compute=lambda: build_classifier(cfg, n_gestures).fit(normalised, labels),
        save=lambda clf: CacheEntry(data=clf.to_dict()), load=load, record=record,
    )


def fit_experiment(cfg: RunConfig, loaded: LoadedData | None = None, cache: StageCache | None = None,
                   extensions: Extensions | None = None) -> Experiment:
    """Load (or take) the data, extract and normalise features, fit the GMM and decide every video.

    ``cache`` (optional) serves and stores the data, features and model stages by content key;
    ``extensions`` add the caller's data sources (:mod:`repro.run.extensions`).
    """
    timings: dict[str, float] = {}
    record: dict[str, dict[str, Any]] = {}
    cache = cache if cache is not None else StageCache(enabled=False)
    if cfg.model.n_components is not None and cfg.model.n_components < 1:
        raise ConfigError(f"model.n_components must be >= 1 or null, got {cfg.model.n_components}")
    with timed(timings, "data"):
        if loaded is None:
            loaded = _data_stage(cfg, cache, record, extensions)
        else:
            record["data"] = {"key": None, "hit": False}
    data = loaded.data
    log.info("[data] %d videos x %d frames from %s", data.n_videos, data.n_frames, data.source)
    train = data.meta["split"].to_numpy() == "train"
    f = cfg.features
    extractor = VarianceFeatures(
        f.kind.value, z_reference=f.z_reference.value, min_valid_frames=f.min_valid_frames,
        fps=data.fps, n_segments=f.temporal_segments,
    )
    with timed(timings, "features"):
        features, normalised, normaliser = _features_stage(cfg, extractor, data, train, cache, record)
    with timed(timings, "model"):
        clf = _model_stage(cfg, normalised[train], data.meta["gesture"].to_numpy()[train], cache, record)
    log.info(
        "[model] %s EM, K=%d, %s covariance: %d iterations, converged=%s, mean log-likelihood %.4f%s",
        clf.backend, clf.n_components_, clf.covariance_type, clf.n_iter_, clf.converged_, clf.lower_bound_,
        " (cached)" if record["model"]["hit"] else "",
    )
    with timed(timings, "voting"):
        decision = clf.decide(normalised)
    return Experiment(loaded, features, normalised, extractor, normaliser, clf, decision, timings, record)
