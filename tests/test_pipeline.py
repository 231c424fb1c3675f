"""`repro run` end to end on small real configs: files, contract, determinism, import path."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import silhouette_score

from repro.claims import VERDICTS
from repro.config import DataSource, Backend
from repro.data.table import write_table
from repro.data.load import load_landmarks
from repro.errors import DataError, ModelError
from repro.run.manifest import REQUIRED_FILES
from repro.run.experiment import TIMING_METRICS
from repro.run.pipeline import run_pipeline

CONTRACT_METRICS = (
    "silhouette_train", "silhouette_test", "baseline_silhouette_train", "baseline_silhouette_test",
    "accuracy_test", "accuracy_people", "baseline_accuracy_test", "ari_train", "nmi_train",
    "recognition_time_s_per_clip",
)


@pytest.fixture(scope="module")
def small_results(tmp_path_factory):
    import sys
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
    from conftest import SMALL, compose

    out = tmp_path_factory.mktemp("run")
    results = run_pipeline(compose("run", SMALL), out)
    return out, results


def test_writes_the_output_contract(small_results):
    out, results = small_results
    for name in REQUIRED_FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    on_disk = json.loads((out / "results.json").read_text())
    for key in ("metrics", "claims", "mapping", "dataset_sha256", "config", "versions"):
        assert key in on_disk
    for key in CONTRACT_METRICS:
        assert key in on_disk["metrics"], key
    claim_ids = {c["id"] for c in on_disk["claims"]}
    assert {"table3_silhouette_proposed", "realtime_accuracy", "detection_time_per_frame"} <= claim_ids
    assert all(c["verdict"] in VERDICTS for c in on_disk["claims"])
    assert sorted(on_disk["mapping"].values()) == sorted(["wave", "pick", "stack", "push"])


def test_features_csv_reproduces_the_silhouette(small_results):
    out, results = small_results
    frame = pd.read_csv(out / "features.csv")
    assert list(frame.columns) == ["video_id", "split", "gesture", "landmark", "f_x", "f_y", "f_z", "component", "predicted"]
    for split in ("train", "test"):
        part = frame[frame["split"] == split]
        score = silhouette_score(part[["f_x", "f_y", "f_z"]].to_numpy(), part["component"].to_numpy())
        assert score == pytest.approx(results["metrics"][f"silhouette_{split}"], abs=1e-12)
    # the voted gesture is the majority of the mapped components, video by video
    mapping = {int(k): v for k, v in results["mapping"].items()}
    for vid, rows in frame.groupby("video_id"):
        votes = rows["component"].map(mapping).value_counts()
        assert rows["predicted"].iloc[0] in votes.index[votes == votes.max()]


def test_training_features_are_zscored_on_train_only(small_results):
    out, _ = small_results
    frame = pd.read_csv(out / "features.csv")
    train = frame[frame["split"] == "train"][["f_x", "f_y", "f_z"]].to_numpy()
    np.testing.assert_allclose(train.mean(axis=0), 0.0, atol=1e-9)
    np.testing.assert_allclose(train.std(axis=0), 1.0, atol=1e-9)


def _metrics_without_timing(results):
    return {k: v for k, v in results["metrics"].items() if k not in TIMING_METRICS}


def test_same_config_and_seed_give_identical_results(small_run_config, tmp_path):
    a = run_pipeline(small_run_config(), tmp_path / "a")
    b = run_pipeline(small_run_config(), tmp_path / "b")
    assert _metrics_without_timing(a) == _metrics_without_timing(b)
    assert (tmp_path / "a" / "features.csv").read_bytes() == (tmp_path / "b" / "features.csv").read_bytes()
    assert (tmp_path / "a" / "model.json").read_bytes() == (tmp_path / "b" / "model.json").read_bytes()
    c = run_pipeline(small_run_config("seed=1"), tmp_path / "c")
    assert c["dataset_sha256"] != a["dataset_sha256"]


def test_paper_and_sklearn_backends_agree(small_run_config, tmp_path):
    paper = run_pipeline(small_run_config("model.backend=paper"), tmp_path / "p")
    sk = run_pipeline(small_run_config("model.backend=sklearn"), tmp_path / "s")
    # With several EM starts, starts that reach the same optimum tie to ~1e-14, so the two
    # backends may keep differently numbered copies of it: compare the decisions, not the labels.
    assert [p["predicted"] for p in paper["predictions"]] == [p["predicted"] for p in sk["predictions"]]
    for key, value in _metrics_without_timing(paper).items():
        if isinstance(value, float):
            assert sk["metrics"][key] == pytest.approx(value, abs=1e-6), key
        else:
            assert sk["metrics"][key] == value, key


def test_imported_table_runs_the_same_way(small_run_config, tmp_path):
    cfg = small_run_config()
    data = load_landmarks(cfg.data, seed=cfg.seed).data
    table = write_table(data, tmp_path / "landmarks.csv.gz")
    imported = dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, source=DataSource.landmarks, path=str(table)))
    a = run_pipeline(cfg, tmp_path / "synthetic")
    b = run_pipeline(imported, tmp_path / "imported")
    assert a["dataset_sha256"] == b["dataset_sha256"]
    assert _metrics_without_timing(a) == _metrics_without_timing(b)


def test_failed_run_writes_no_results(small_run_config, tmp_path):
    bad = small_run_config("data.min_valid_frames=1000")
    with pytest.raises(DataError, match="fewer than 1000 frames"):
        run_pipeline(bad, tmp_path / "x")
    assert not (tmp_path / "x" / "results.json").exists()


def test_too_many_components_is_a_model_error(small_run_config, tmp_path):
    with pytest.raises(ModelError):
        run_pipeline(small_run_config("model.granularity=videos", "model.n_components=500"), tmp_path / "k")


@pytest.mark.parametrize(
    "overrides",
    [
        ("features=temporal",),
        ("features=velocity", "features.normalise=log_zscore"),
        ("features=range", "features.normalise=robust"),
        ("model.covariance_type=diag", "voting=sum_log_prob", "model.mapping=majority"),
        ("model.granularity=videos", "model.covariance_type=diag"),
        ("features.z_reference=wrist",),
        ("model.n_components=6", "model.init_params=k-means++"),
        ("baseline=none",),
    ],
)
def test_ablation_options_run(small_run_config, tmp_path, overrides):
    results = run_pipeline(small_run_config(*overrides), tmp_path / "r")
    assert 0.0 <= results["metrics"]["accuracy_test"] <= 1.0
    assert len(results["claims"]) >= 10
