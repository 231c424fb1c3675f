"""`repro calibrate` and the calibrated data preset."""
from __future__ import annotations

import json
import logging
import re

import numpy as np
import pytest
import yaml

from repro.app.calibrate import CALIBRATE_KEYS, _bisect, calibrate, training_silhouette, variability_overrides
from repro.pipeline import run_pipeline
from repro.synth.persons import PersonDistribution

from conftest import CONF, SMALL, compose


def test_variability_scale_keeps_centres_and_scales_spreads():
    d = PersonDistribution()
    one, zero, half = variability_overrides(1.0), variability_overrides(0.0), variability_overrides(0.5)
    assert one["amplitude"]["low"] == pytest.approx(d.amplitude.low)
    assert one["style_deg"] == pytest.approx(d.style_deg)
    assert zero["amplitude"]["low"] == zero["amplitude"]["high"] == pytest.approx((d.amplitude.low + d.amplitude.high) / 2)
    assert zero["style_deg"] == 0.0
    assert half["tempo"]["high"] - half["tempo"]["low"] == pytest.approx((d.tempo.high - d.tempo.low) / 2, rel=1e-5)


def test_bisect_finds_a_crossing_and_gives_up_honestly():
    trace: list = []
    x, fx = _bisect(lambda v: 1 - v, 0.0, 1.0, 1.0, 0.0, 0.3, 0.01, 30, trace)
    assert abs(fx - 0.3) <= 0.01 and abs(x - 0.7) <= 0.01
    assert _bisect(lambda v: 1.0 if v < 0.5 else 0.0, 0.0, 1.0, 1.0, 0.0, 0.3, 0.01, 10, []) is None


def _calibrate_cfg(tmp_path, *extra):
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = hydra_compose("calibrate", overrides=[*SMALL, *extra])
    GlobalHydra.instance().clear()
    return cfg


def test_calibrate_writes_a_preset_that_reproduces_its_target(tmp_path, caplog):
    """A small, quick calibration whose target is known to be reachable: the silhouette the
    pipeline gives at variability 0.5 on two seeds."""
    probe = _calibrate_cfg(tmp_path)
    from omegaconf import OmegaConf

    from repro.config import RunConfig

    def at(seed, v):
        c = OmegaConf.create(OmegaConf.to_container(probe, resolve=False))
        for key in CALIBRATE_KEYS:  # the command's keys: what remains is the run's config
            c.pop(key, None)
        c.seed = seed
        c.data.synth.persons = OmegaConf.merge(c.data.synth.persons, variability_overrides(v))
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(RunConfig), c))

    target = float(np.mean([training_silhouette(at(s, 0.5)) for s in (0, 1)]))
    out = tmp_path / "preset.yaml"
    committed = (CONF / "data" / "paper_calibrated.yaml").read_bytes()
    cfg = _calibrate_cfg(tmp_path, f"calibrate.target={target}", "calibrate.seeds=[0,1]",
                         "calibrate.difficulty_grid=[0.0,1.0]", f"calibrate.output={out}")
    with caplog.at_level(logging.INFO, logger="repro"):
        report = calibrate(cfg, tmp_path / "run", conf=CONF)
    # quiet by default: the search's own summary lines, not one per fit (~10 fits here)
    assert len([r for r in caplog.records if r.levelno == logging.INFO]) <= 3, [r.getMessage() for r in caplog.records]
    # the preset goes to the run directory only; conf/ and calibrate.output wait for install=true
    assert report["preset"] == str(tmp_path / "run" / "paper_calibrated.yaml") and "installed" not in report
    assert not out.exists() and (CONF / "data" / "paper_calibrated.yaml").read_bytes() == committed
    out.write_text((tmp_path / "run" / "paper_calibrated.yaml").read_text())
    if report["knob"] == "difficulty":  # possible in principle; the data decide
        assert report["difficulty_reaches_target"]
    else:
        assert "cannot reach" in report["note"] and report["value"] == pytest.approx(0.5)
    assert report["within_tolerance"] and abs(report["silhouette_train_mean"] - target) <= 0.01
    text = out.read_text()
    assert "WRITTEN BY `repro calibrate`" in text and "per seed" in text
    body = yaml.safe_load(text)
    assert body["defaults"][0] == "synthetic"
    assert body["calibrated_claims"] == ["table3_silhouette_proposed"]  # the one claim the search targets
    saved = json.loads((tmp_path / "run" / "calibration.json").read_text())
    assert saved["difficulty_response"] and len(saved["verification"]) == 2


def test_calibrated_preset_labels_table3_calibrated_and_the_rest_out_of_sample(tmp_path):
    res = run_pipeline(compose("run", ["data=paper_calibrated", "seed=8", *SMALL]), tmp_path)  # 0-7 calibrated it
    status = {c["id"]: c["status"] for c in res["claims"]}
    assert status["table3_silhouette_proposed"] == "calibrated"
    for cid in ("table3_silhouette_baseline",  # never a target of the search: out of sample
                "table4_silhouette_proposed", "table4_silhouette_baseline", "realtime_accuracy",
                "table3_proposed_beats_baseline", "table4_proposed_beats_baseline"):
        assert status[cid] == "out-of-sample", cid
    assert "| calibrated |" in (tmp_path / "claims.md").read_text()
    plain = run_pipeline(compose("run", SMALL), tmp_path / "plain")
    assert {c["status"] for c in plain["claims"]} == {"out-of-sample"}


def test_committed_preset_reproduces_table3_over_its_seeds(tmp_path):
    """The committed conf/data/paper_calibrated.yaml gives the paper's training silhouette
    (Table III's, +- 0.01) as a mean over the seeds its header names, with the full pipeline, and the
    figure in its header is the one measured here. (A change of the generator that moves the
    silhouette fails this test: rerun `repro calibrate`.)"""
    text = (CONF / "data" / "paper_calibrated.yaml").read_text()
    seeds = json.loads(re.search(r"over seeds (\[[0-9, ]+\])", text).group(1))
    # the calibration's own seeds, which a run refuses: here the calibration itself is checked
    assert seeds == compose("run", ["data=paper_calibrated", "seed=8"]).data.calibration_seeds
    cfgs = [compose("run", ["data=paper_calibrated", f"seed={s}", "data.calibration_seeds=[]", "metrics.timing_repeats=1"])
            for s in seeds]
    (paper,) = [c.paper_value for c in cfgs[0].paper.claims if c.id == "table3_silhouette_proposed"]
    values = [run_pipeline(c, tmp_path / str(s))["metrics"]["silhouette_train"] for c, s in zip(cfgs, seeds)]
    assert abs(np.mean(values) - paper) <= 0.01, values
    recorded = re.search(r"silhouette_train mean ([0-9.]+)", text).group(1)
    assert f"{np.mean(values):.4f}" == recorded
