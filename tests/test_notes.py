"""The reviewer-notes stage and run provenance (what the report's notes and provenance quote)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from repro.evaluation.stats import proportion_interval
from repro.run.experiment import fit_experiment
from repro.run.pipeline import run_pipeline


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    from conftest import SMALL, compose

    cfg = compose("run", SMALL)
    out = tmp_path_factory.mktemp("notes") / "run"
    results = run_pipeline(cfg, out)
    return cfg, out, results


def test_time_reversal_leaves_variance_predictions_unchanged_but_not_temporal_features(small):
    _, _, results = small
    t = results["reviewer_notes"]["time_order"]
    assert t["run_kind"] == "variance"
    var, tmp = t["features"]["variance"], t["features"]["temporal"]
    assert var["from_run_model"] and not tmp["from_run_model"]
    for split in ("test", "people"):
        sp = var["splits"][split]
        assert sp["same_prediction"] == sp["n_clips"] > 0
        assert sp["accuracy_original"] == sp["accuracy_reversed"]
    assert var["max_abs_feature_change"] < 1e-9  # variance is order-free up to rounding
    assert tmp["max_abs_feature_change"] > 0.1  # the temporal feature is not


def test_time_reversal_really_reverses_clips(small):
    """Cross-check the note against an independent computation on the fitted experiment."""
    cfg, _, results = small
    exp = fit_experiment(cfg)
    mask = exp.mask("people")
    clips = exp.loaded.data.landmarks[mask]
    rev = exp.normaliser.transform(exp.extractor.transform(clips[:, ::-1]))
    same = int((exp.classifier.predict(rev) == exp.predicted[mask]).sum())
    assert same == results["reviewer_notes"]["time_order"]["features"]["variance"]["splits"]["people"]["same_prediction"]


def test_silhouette_note_and_per_sample_file_agree_with_the_metrics(small):
    _, out, results = small
    sil = results["reviewer_notes"]["silhouette"]
    m = results["metrics"]
    samples = pd.read_csv(out / "silhouette_samples.csv")
    for split in ("train", "test"):
        e = sil["splits"][split]
        assert e["silhouette_model_labels"] == m[f"silhouette_{split}"]
        assert e["ari"] == m[f"ari_{split}"] and e["accuracy"] == m[f"accuracy_{split}"]
        sub = samples[samples["split"] == split]
        assert len(sub) == e["n_points"] == m[f"n_{split}_videos"] * 21
        # the per-sample values average to the run's silhouette score (6 significant digits in the CSV)
        assert sub["silhouette"].mean() == pytest.approx(m[f"silhouette_{split}"], abs=1e-5)
        assert 0.0 <= e["between_video_share"] <= 1.0
        assert -1 <= e["silhouette_true_labels"] <= 1


def test_mapping_note_counts_match_the_contingency_table(small):
    _, _, results = small
    mp = results["reviewer_notes"]["mapping"]
    cont = np.asarray(results["contingency"])
    classes = results["classes"]
    assert mp["train_points"] == cont.sum() == results["metrics"]["n_train_points"]
    mapped = [classes.index(results["mapping"][str(k)]) for k in range(cont.shape[0])]
    assert mp["train_points_agreeing"] == sum(cont[k, c] for k, c in enumerate(mapped))
    assert mp["one_to_one"] == (len(set(mapped)) == len(classes))


def test_z_reference_note_has_both_conventions_and_wrist_z_hides_depth(small):
    _, _, results = small
    z = results["reviewer_notes"]["z_reference"]
    assert z["used"] == "camera" and z["other"] == "wrist" and z["error"] is None
    cam, wrist = z["conventions"]["camera"], z["conventions"]["wrist"]
    assert cam["accuracy"]["people"] == results["metrics"]["accuracy_people"]
    # subtracting the wrist's depth removes the push's motion toward the camera
    assert wrist["mean_abs_raw_z_feature"]["push"] < cam["mean_abs_raw_z_feature"]["push"]


def test_paper_realtime_interval_is_wilson_of_48_of_50(small):
    _, _, results = small
    p = results["reviewer_notes"]["paper_realtime"]
    assert (p["correct"], p["n"]) == (48, 50)
    low, high = proportion_interval(48, 50)
    assert (p["ci_low"], p["ci_high"]) == (low, high)
    assert 0.86 < low < 0.87 and 0.98 < high < 0.99
    claim = next(c for c in results["claims"] if c["id"] == "realtime_accuracy")
    assert claim["paper_interval"] == pytest.approx([low, high], abs=1e-4)


def test_notes_can_be_switched_off(tmp_path):
    from conftest import SMALL, compose

    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "silhouette_samples.csv").write_text("stale\n")  # from an earlier run in the same dir
    results = run_pipeline(compose("run", SMALL + ["notes.enabled=false"]), tmp_path / "r")
    assert results["reviewer_notes"] == {"enabled": False, "reason": "notes.enabled=false"}
    assert not (tmp_path / "r" / "silhouette_samples.csv").exists()
    assert json.loads((tmp_path / "r" / "results.json").read_text())["reviewer_notes"]["enabled"] is False


def test_notes_survive_options_the_refits_cannot_copy(tmp_path):
    """log normalisation cannot apply to the signed temporal feature: the refit drops it."""
    from conftest import SMALL, compose

    results = run_pipeline(compose("run", SMALL + ["features=velocity", "features.normalise=log_zscore"]), tmp_path / "r")
    features = results["reviewer_notes"]["time_order"]["features"]
    assert list(features) == ["velocity", "variance", "temporal"]
    assert features["temporal"]["normalise"] == "zscore"
    assert features["velocity"]["from_run_model"]


def test_provenance_records_git_and_machine_but_no_command_from_python(small):
    _, _, results = small
    prov = results["provenance"]
    assert prov["command"] is None and prov["argv"] is None  # called from pytest, not `repro run`
    git = prov["git"]
    if git["commit"] is not None:
        assert len(git["commit"]) == 40 and isinstance(git["dirty"], bool)
        assert all(not f.startswith(" ") for f in git["dirty_files"])
    else:
        assert git["reason"]
    assert prov["machine"]["cpu_count"] >= 1


def test_notes_stage_is_cheap(small):
    _, _, results = small
    assert results["timings"]["notes"] < 5.0
