"""The files of a finished run: the experiment's outputs rendered for :mod:`repro.run.manifest`."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from repro.store.cache import CacheEntry, StageCache
from repro.config import RunConfig
from repro.run.experiment import Experiment
from repro.features import feature_names
from repro.run.manifest import FEATURES_FILE, RunProducts, write_run
from repro.run.stages import cached_stage
from repro.store.table_files import csv_text

__all__ = ["write_outputs"]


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
    return cached_stage(cache, "outputs", config=name, inputs={"evaluation": exp.cache["evaluation"]["key"]},
                        compute=make, save=lambda text: CacheEntry(data={"text": text}),
                        load=lambda entry: entry.data["text"])


def write_outputs(exp: Experiment, results: dict, cfg: RunConfig, out_dir: Path,
                  cache: StageCache | None = None, silhouette_samples: pd.DataFrame | None = None,
                  realism: dict | None = None) -> None:
    """Write the run directory (every file of :data:`repro.run.manifest.RUN_FILES`; results.json
    last, so it marks a complete run)."""
    features_text = _cached_text(cache, exp, FEATURES_FILE, lambda: csv_text(_features_frame(
        exp, cfg.features.temporal_segments)))
    model = {"classifier": exp.classifier.to_dict(), "normaliser": exp.normaliser.to_dict(),
             "features": exp.extractor.get_params()}
    write_run(RunProducts(results, features_text, model, silhouette_samples, realism), out_dir)
