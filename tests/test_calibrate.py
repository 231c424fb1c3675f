"""`repro calibrate` and the calibrated data preset."""
from __future__ import annotations

import json
import logging
import re

import numpy as np
import pytest
import yaml

from repro.app.calibrate import CALIBRATE_KEYS, _bisect, calibrate, training_silhouette
from repro.app.calibrate_preset import variability_overrides
from repro.run.pipeline import run_pipeline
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


def test_calibrate_writes_a_preset_that_reproduces_its_target(tmp_path, caplog, monkeypatch):
    """A small, quick calibration whose target is known to be reachable: the silhouette the
    pipeline gives at variability 0.5 on two seeds (the search's mechanics; the 20-seed minimum
    is lowered for it, and its tolerance is what two seeds resolve)."""
    import repro.app.calibrate as calibrate_module

    monkeypatch.setattr(calibrate_module, "MIN_SEEDS", 2)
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
    # quiet by default: the search's own summary lines and rate-limited progress, not one line per
    # fit (~10 fits here): the first fit, one line per 5 s at most, and the last
    info = [r.getMessage() for r in caplog.records if r.levelno == logging.INFO]
    progress = [m for m in info if m.startswith("[")]
    assert len(info) - len(progress) <= 3 and 1 <= len(progress) <= 2 + int(report.get("seconds", 60) // 5), info
    # the preset goes to the run directory only; conf/ and calibrate.output wait for install=true
    assert report["preset"] == str(tmp_path / "run" / "paper_calibrated.yaml") and "installed" not in report
    assert not out.exists() and (CONF / "data" / "paper_calibrated.yaml").read_bytes() == committed
    out.write_text((tmp_path / "run" / "paper_calibrated.yaml").read_text())
    tol = report["tolerance"]
    if report["knob"] == "difficulty":  # possible in principle; the data decide
        assert report["difficulty_reaches_target"]
    else:  # common random numbers: 0.5 gives the target exactly, any knob within tol is as good
        assert "cannot reach" in report["note"]
        assert any(abs(m - target) <= tol for m in [r["mean"] for r in report["search_trace"]] +
                   list(report["variability_bounds_response"].values()))
    assert tol == report["tolerance_derived"] == calibrate_module.derived_tolerance(
        [r["per_seed"] for r in report["difficulty_response"]])
    assert report["within_tolerance"] and abs(report["silhouette_train_mean"] - target) <= tol
    lo, hi = report["silhouette_train_ci"]
    assert lo <= target <= hi
    text = out.read_text()
    assert "WRITTEN BY `repro calibrate`" in text and "per seed" in text
    body = yaml.safe_load(text)
    assert body["defaults"][0] == "synthetic"
    assert body["calibrated_claims"] == ["table3_silhouette_proposed"]  # the one claim the search targets
    saved = json.loads((tmp_path / "run" / "calibration.json").read_text())
    assert saved["difficulty_response"] and len(saved["verification"]) == 2


def test_calibrated_preset_labels_table3_calibrated_and_the_rest_out_of_sample(tmp_path):
    res = run_pipeline(compose("run", ["data=paper_calibrated", "seed=20", *SMALL]), tmp_path)  # 0-19 calibrated it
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
    assert seeds == compose("run", ["data=paper_calibrated", "seed=20"]).data.calibration_seeds
    cfgs = [compose("run", ["data=paper_calibrated", f"seed={s}", "data.calibration_seeds=[]", "metrics.timing_repeats=1"])
            for s in seeds]
    (paper,) = [c.paper_value for c in cfgs[0].paper.claims if c.id == "table3_silhouette_proposed"]
    values = [run_pipeline(c, tmp_path / str(s))["metrics"]["silhouette_train"] for c, s in zip(cfgs, seeds)]
    assert abs(np.mean(values) - paper) <= 0.01, values
    recorded = re.search(r"silhouette_train mean ([0-9.]+)", text).group(1)
    assert f"{np.mean(values):.4f}" == recorded


def test_derived_tolerance_is_the_t_half_width_of_a_mean_over_the_seeds():
    """Two candidates on the same 4 seeds: their means differ (the knob), their spreads are
    pooled: t(0.975, 6) * sqrt(pooled variance / 4)."""
    from scipy import stats as st

    from repro.app.calibrate import derived_tolerance

    a, b = [0.50, 0.54, 0.58, 0.62], [0.70, 0.71, 0.79, 0.80]
    pooled = (np.var(a, ddof=1) * 3 + np.var(b, ddof=1) * 3) / 6
    assert derived_tolerance([a, b]) == pytest.approx(st.t.ppf(0.975, 6) * np.sqrt(pooled / 4))
    # the knob's effect (the difference of the means) is not seed noise
    assert derived_tolerance([a, [x + 0.3 for x in a]]) == pytest.approx(derived_tolerance([a]) * st.t.ppf(0.975, 6)
                                                                       / st.t.ppf(0.975, 3))


@pytest.mark.parametrize("extra, message", [
    (["calibrate.seeds=[0,1,2,3,4,5,6,7]"], "8 distinct seed"),
    (["calibrate.calibrated_claims=[table3_silhouette_proposed,table3_silhouette_baseline]"], "expected one claim"),
])
def test_calibrate_refuses_too_few_seeds_and_untargeted_claims_before_any_fit(tmp_path, monkeypatch, extra, message):
    import repro.app.calibrate as calibrate_module
    from repro.errors import ConfigError

    def no_fit(*a, **k):
        raise AssertionError("a fit ran before the config was checked")

    monkeypatch.setattr(calibrate_module, "training_silhouette", no_fit)
    cfg = _calibrate_cfg(tmp_path, *extra)
    with pytest.raises(ConfigError, match=message):
        calibrate(cfg, tmp_path / "run", conf=CONF)
    assert not (tmp_path / "run" / "calibration.json").exists()


@pytest.mark.slow  # 20 run configs composed (~1 s each under load), no fit
def test_a_tolerance_below_the_seeds_resolution_is_refused(tmp_path, monkeypatch):
    """0.01 against 20 seeds whose silhouettes spread by 0.05 (half-width ~0.023): refused once
    the spread is measured (step 1), before any search or preset."""
    import repro.app.calibrate as calibrate_module
    from repro.errors import ConfigError

    spread = {s: 0.05 * ((s * 7919) % 11 - 5) / 5 for s in range(20)}
    monkeypatch.setattr(calibrate_module, "training_silhouette", lambda c: 0.6 + spread[c.seed])
    cfg = _calibrate_cfg(tmp_path, "calibrate.tolerance=0.01", "calibrate.difficulty_grid=[0.0]")
    with pytest.raises(ConfigError, match="calibrate.tolerance=0.01 is below"):
        calibrate(cfg, tmp_path / "run", conf=CONF)
    assert not (tmp_path / "run" / "paper_calibrated.yaml").exists()
