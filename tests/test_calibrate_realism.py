"""`repro calibrate target=realism`: the preset, the evidence, the seeds, and what it never computes."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from conftest import compose, run_cli
from repro.app.calibrate_realism import calibrate_to_realism
from repro.config import CalibrationTarget, RealismCalibrationSettings
from repro.errors import ConfigError
from repro.realism.statistics import STATISTICS
from repro.realism.calibration import SEARCH_SEED

pytest.importorskip("pose_format")
from test_data_pose_source import make_lexicon  # noqa: E402

TINY = dict(videos_per_gesture=2, candidates=2, rounds=1, seeds_per_candidate=2)


@pytest.fixture
def lexicon(tmp_path):
    return make_lexicon(tmp_path / "lexicon")


@pytest.fixture
def forbid_claim_metrics(monkeypatch):
    """Any silhouette, fitted experiment or accuracy during the calibration fails the test."""
    import sklearn.metrics

    import repro.run.experiment
    import repro.evaluation.metrics

    def boom(*a, **k):
        raise AssertionError("the realism calibration computed a claim metric")

    monkeypatch.setattr(sklearn.metrics, "silhouette_score", boom)
    monkeypatch.setattr(repro.evaluation.metrics, "silhouette", boom)
    monkeypatch.setattr(repro.run.experiment, "fit_experiment", boom)
    monkeypatch.setattr(repro.evaluation.metrics, "wilson_interval", boom, raising=False)


def test_writes_preset_and_evidence_into_the_run_dir_only(lexicon, tmp_path, forbid_claim_metrics):
    conf = tmp_path / "conf"
    out = tmp_path / "run"
    report = calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), **TINY), out, conf=conf)
    assert not (conf / "data" / "realistic.yaml").exists()  # not installed without the flag
    preset = yaml.safe_load((out / "realistic.yaml").read_text())
    assert preset["realism_evidence"] is True and "calibrated_claims" not in preset
    assert preset["synth"]["sensor"]["xy_noise_px"] == report["knobs"]["xy_noise_px"]
    assert report["seed"] >= SEARCH_SEED and report["seeds"] == [report["seed"], report["seed"] + 1]
    assert report["check_seeds"] == [report["seed"] + 2, report["seed"] + 3]  # fresh seeds, pooled
    assert preset["calibration_seeds"] == report["seeds"] + report["check_seeds"]
    assert report["objective_search"] in [t["objective"] for t in report["trace"]]
    assert set(report["knobs"]) == set(report["knob_ranges"]) == set(report["consistent_ranges"])
    assert set(report["distances"]) == set(STATISTICS)
    evidence = json.loads((out / "realism.json").read_text())
    assert set(evidence["values"]) == {"uncalibrated", "calibrated", "real"}
    assert evidence["seed"] >= SEARCH_SEED and not set(evidence["seeds"]) & set(report["seeds"] + report["check_seeds"])
    assert len(evidence["values"]["real"]["bone_cv"]) == 24  # 4 languages x 2 letters x 3, left-only skipped
    assert set(evidence["distances"]["calibrated"]) == set(STATISTICS)


@pytest.fixture
def verdict(monkeypatch):
    """Set which statistics the calibration reports as not closer than the uncalibrated generator."""
    import repro.app.calibrate_realism as app

    real = app.calibrate_realism

    def set_to(not_closer):
        def fake(*a, **k):
            result = real(*a, **k)
            result.not_closer = dict(not_closer)
            return result

        monkeypatch.setattr(app, "calibrate_realism", fake)

    return set_to


def test_install_flag_installs_a_preset_closer_on_every_matched_statistic(lexicon, tmp_path, verdict):
    verdict({"wrist_travel": "motion"})  # a reported statistic does not block the install
    conf = tmp_path / "conf"
    report = calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), install=True, **TINY),
                                  tmp_path / "r", conf=conf)
    assert report["closer_on_every_matched"] is True
    assert (conf / "data" / "realistic.yaml").read_text() == (tmp_path / "r" / "realistic.yaml").read_text()


def test_install_flag_refuses_a_preset_not_closer_on_a_matched_statistic(lexicon, tmp_path, verdict):
    verdict({"jitter": "traded"})
    conf = tmp_path / "conf"
    report = calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), install=True, **TINY),
                                  tmp_path / "r", conf=conf)
    assert not (conf / "data" / "realistic.yaml").exists()
    assert "jitter" in report["not_installed"] and (tmp_path / "r" / "realistic.yaml").exists()
    saved = json.loads((tmp_path / "r" / "realism_calibration.json").read_text())
    assert saved["not_closer"] == {"jitter": "traded"} and saved["distances"]["jitter"]["closer"] is False


def test_reported_seeds_are_refused(lexicon, tmp_path):
    with pytest.raises(ConfigError, match=f">= {SEARCH_SEED}"):
        calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), seed=3, **TINY), tmp_path / "r", conf=tmp_path)


def test_missing_lexicon_is_a_one_line_config_error(tmp_path):
    with pytest.raises(ConfigError, match="make real-hands") as err:
        calibrate_to_realism(RealismCalibrationSettings(lexicon=str(tmp_path / "none")), tmp_path / "r", conf=tmp_path)
    assert "\n" not in str(err.value)


def test_target_is_a_config_choice():
    cfg = compose("calibrate", ["target=realism", "realism.rounds=1"])
    assert cfg.target == CalibrationTarget.realism and cfg.realism.seed == SEARCH_SEED
    assert compose("calibrate").target == CalibrationTarget.table3


@pytest.mark.slow
def test_repro_calibrate_target_realism_cli(lexicon, tmp_path):
    out = tmp_path / "run"
    proc = run_cli("calibrate", "target=realism", f"realism.lexicon={lexicon}", "realism.videos_per_gesture=2",
                   "realism.rounds=1", "realism.candidates=2", f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert {"realistic.yaml", "realism.json", "realism_calibration.json"} <= {p.name for p in out.iterdir()}


def test_a_statistic_not_closer_installs_only_when_accepted_by_name(lexicon, tmp_path, verdict):
    """realism.accept_not_closer=[jitter] installs a preset not nearer on jitter, and its header
    says it was accepted; another statistic not nearer still blocks; an unknown name is refused
    before the search."""
    verdict({"jitter": "traded"})
    conf = tmp_path / "conf"
    settings = RealismCalibrationSettings(lexicon=str(lexicon), install=True, accept_not_closer=["jitter"], **TINY)
    report = calibrate_to_realism(settings, tmp_path / "r", conf=conf)
    text = (conf / "data" / "realistic.yaml").read_text()
    assert report["accepted_not_closer"] == ["jitter"] and "jitter (accepted: realism.accept_not_closer)" in text
    verdict({"jitter": "traded", "bone_cv": "traded"})
    report = calibrate_to_realism(settings, tmp_path / "r2", conf=tmp_path / "conf2")
    assert "bone_cv" in report["not_installed"] and not (tmp_path / "conf2" / "data" / "realistic.yaml").exists()
    with pytest.raises(ConfigError, match="accept_not_closer"):
        calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), accept_not_closer=["wrist_travel"], **TINY),
                             tmp_path / "r3", conf=tmp_path)
    assert not (tmp_path / "r3").exists()


def test_a_refinement_moves_only_its_knobs_from_the_base_and_is_judged_against_the_defaults(lexicon, tmp_path):
    """realism.base=<preset> realism.knobs=[...]: the search starts from the preset's synth settings,
    moves only the named knobs, keeps the preset's calibration seeds, says so in the header, and
    compares with the generator's defaults (its "uncalibrated" distances are those of a plain fit
    on the same seeds); an unknown knob or base is refused before any work."""
    conf = tmp_path / "conf"
    (conf / "data").mkdir(parents=True)
    (conf / "data" / "start.yaml").write_text(yaml.safe_dump({
        "calibration_seeds": [100000, 100001],
        "synth": {"sensor": {"xy_noise_px": 0.5, "ar_noise_px": 2.0, "ar_coef": 0.5}}}))
    settings = RealismCalibrationSettings(lexicon=str(lexicon), base="start", knobs=["edge_dropout"],
                                          **{**TINY, "seed": SEARCH_SEED + 40})
    report = calibrate_to_realism(settings, tmp_path / "r", conf=conf)
    knobs = report["knobs"]
    assert (knobs["xy_noise_px"], knobs["ar_noise_px"], knobs["ar_coef"]) == (0.5, 2.0, 0.5)
    assert set(report["knob_ranges"]) == {"edge_dropout"} and report["base"] == "start"
    assert {tuple(t["knobs"][k] for k in ("xy_noise_px", "ar_coef")) for t in report["trace"]} == {(0.5, 0.5)}
    text = (tmp_path / "r" / "realistic.yaml").read_text()
    assert "# Refined from data=start" in text and "['edge_dropout']" in text
    preset = yaml.safe_load(text)
    assert preset["calibration_seeds"] == [100000, 100001] + report["seeds"] + report["check_seeds"]
    plain = calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), **{**TINY, "seed": SEARCH_SEED + 40}),
                                 tmp_path / "p", conf=conf)
    for name, d in report["distances"].items():
        np.testing.assert_equal(d["uncalibrated"], plain["distances"][name]["uncalibrated"], err_msg=name)
    for bad, match in ((dict(knobs=["focal_px"]), "realism.knobs"), (dict(base="nope"), "realism.base")):
        with pytest.raises(ConfigError, match=match) as err:
            calibrate_to_realism(RealismCalibrationSettings(lexicon=str(lexicon), **bad, **TINY), tmp_path / "x", conf=conf)
        assert "\n" not in str(err.value)
    assert not (tmp_path / "x").exists()
