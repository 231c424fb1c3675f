"""Leave-one-person-out cross-validation (eval=lopo)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from repro.evaluation.crossval import leave_one_person_out
from repro.errors import ConfigError
from repro.model.classifier import GestureGMMClassifier
from repro.run.experiment import fit_experiment
from repro.run.pipeline import run_pipeline

from conftest import SMALL, compose


def test_lopo_run_writes_folds_and_pooled_accuracy(tmp_path):
    cfg = compose("run", SMALL + ["eval=lopo"])
    res = run_pipeline(cfg, tmp_path)
    m, folds = res["metrics"], res["lopo"]
    meta = pd.DataFrame(res["predictions"])
    pool = meta[meta["split"].isin(["train", "test"])]
    assert m["lopo_n_folds"] == pool["person_id"].nunique() == len(folds)
    assert sorted(f["person_id"] for f in folds) == sorted(pool["person_id"].unique())
    assert sum(f["n_videos"] for f in folds) == len(pool)
    pooled = sum(f["correct"] for f in folds) / sum(f["n_videos"] for f in folds)
    assert m["lopo_accuracy"] == pytest.approx(pooled)
    assert m["lopo_accuracy_ci_low"] <= pooled <= m["lopo_accuracy_ci_high"]
    assert m["lopo_accuracy_fold_mean"] == pytest.approx(np.mean([f["accuracy"] for f in folds]))
    lopo_csv = pd.read_csv(tmp_path / "lopo.csv")
    assert list(lopo_csv["person_id"]) == [f["person_id"] for f in folds]
    # the hold-out metrics are still there
    assert m["accuracy_test"] is not None


def test_holdout_has_no_lopo(tmp_path):
    res = run_pipeline(compose("run", SMALL), tmp_path)
    assert res["lopo"] == [] and "lopo_accuracy" not in res["metrics"]
    assert not (tmp_path / "lopo.csv").exists()


def test_each_fold_trains_without_the_held_out_person():
    cfg = compose("run", SMALL)
    exp = fit_experiment(cfg)
    meta = exp.meta
    seen = []

    class Recording(GestureGMMClassifier):
        def fit(self, X, y=None):
            seen.append(len(X))
            return super().fit(X, y)

    folds, metrics, _ = leave_one_person_out(
        exp.features, meta, lambda: Recording(random_state=0), splits=["train", "test"])
    pool = meta["split"].isin(["train", "test"])
    for fold, n_train in zip(folds, seen):
        held = int((pool & (meta["person_id"] == fold["person_id"])).sum())
        assert fold["n_videos"] == held and n_train == int(pool.sum()) - held


def test_lopo_needs_two_persons():
    cfg = compose("run", SMALL + ["data.synth.splits.test_persons=1"])
    exp = fit_experiment(cfg)
    with pytest.raises(ConfigError, match="at least 2 persons"):
        leave_one_person_out(exp.features, exp.meta, lambda: GestureGMMClassifier(), splits=["test"])
