"""The multiverse core (repro.multiverse) on constructed cases: design, ABC conditioning,
robust / world-dependent verdicts and the deciding knob."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from repro.config import KnobSpec, MultiverseConfig
from repro.errors import ConfigError
from repro.multiverse import conditioning, design, verdicts
from repro.realism.calibration import KNOB_RANGES


def _cfg(*knobs):
    return MultiverseConfig(name="t", knobs=list(knobs))


KNOBS = [KnobSpec(name="variability", target="variability", low=0.5, high=1.25),
         KnobSpec(name="train_persons", target="splits.train_persons", low=2, high=8, integer=True),
         KnobSpec(name="ar_coef", target="sensor.ar_coef", range_from="realism")]


# --------------------------------------------------------------------------- design


def test_design_is_seeded_within_ranges_and_integer_where_asked():
    knobs = design.knobs_of(_cfg(*KNOBS))
    assert (knobs[2].low, knobs[2].high) == KNOB_RANGES["ar_coef"]  # one place for the realism ranges
    a = design.design(knobs, 64, seed=3)
    assert a == design.design(knobs, 64, seed=3)
    assert a != design.design(knobs, 64, seed=4)
    assert a != design.design(knobs, 64, method="lhs", seed=3)
    for w in a:
        assert 0.5 <= w["variability"] <= 1.25 and 0.0 <= w["ar_coef"] <= 0.95
        assert w["train_persons"] == int(w["train_persons"]) and 2 <= w["train_persons"] <= 8
    assert {w["train_persons"] for w in a} == set(range(2, 9))  # every integer cell is visited
    # space-filling: every quarter of a continuous knob's range holds a quarter of a 64-point Sobol design
    q = np.histogram([w["variability"] for w in a], bins=4, range=(0.5, 1.25))[0]
    assert q.tolist() == [16, 16, 16, 16]


@pytest.mark.parametrize("knob, field", [
    (KnobSpec(name="x", target="difficulty", low=2.0, high=1.0), "low <= high"),
    (KnobSpec(name="x", target="difficulty"), "expected low and high"),
    (KnobSpec(name="x", target="sensor.focal_px", range_from="realism"), "is not one of"),
    (KnobSpec(name="x", target="sensor.ar_coef", range_from="realism", low=0.1, high=0.2), "not both"),
    (KnobSpec(name="x", target="splits.train_persons", low=1.5, high=4, integer=True), "integer"),
    (KnobSpec(name="", target="difficulty", low=0, high=1), "expected a name"),
])
def test_bad_knobs_are_refused_with_the_field(knob, field):
    with pytest.raises(ConfigError, match=field) as err:
        design.knobs_of(_cfg(knob))
    assert "knobs[0]" in str(err.value)


def test_no_knob_and_duplicate_names_are_refused():
    with pytest.raises(ConfigError, match="knobs is empty"):
        design.knobs_of(_cfg())
    k = KnobSpec(name="x", target="difficulty", low=0, high=1)
    with pytest.raises(ConfigError, match="used twice"):
        design.knobs_of(_cfg(k, k))


# --------------------------------------------------------------------------- conditioning


def test_paper_values_inside_the_worlds_predictive_spread_are_accepted_outside_rejected():
    rng = np.random.default_rng(0)
    world = rng.normal([0.62, 0.60], [0.03, 0.03], size=(20, 2))
    assert conditioning.condition(world, [0.6244, 0.6081]).accepted
    far = conditioning.condition(world, [0.75, 0.6081])
    assert not far.accepted and far.p_value < 0.05 and far.statistic > far.critical


def test_the_tolerance_is_the_worlds_own_spread_not_a_fixed_one():
    rng = np.random.default_rng(1)
    z = rng.standard_normal((20, 2))
    z = (z - z.mean(0)) / z.std(0, ddof=1)
    centre = np.array([0.60, 0.60])
    paper = [0.64, 0.60]  # 0.04 from the centre in every world
    assert conditioning.condition(centre + 0.04 * z, paper).accepted  # wide world: one sd away
    assert not conditioning.condition(centre + 0.01 * z, paper).accepted  # narrow world: four sd away


def test_the_prediction_region_covers_a_new_experiment_95_percent_of_the_time():
    """Hotelling's region, not a chi-square one: with n = 8 replicates the plug-in chi-square
    region (mean and covariance taken as known) covers a new draw only ~81 % of the time."""
    rng = np.random.default_rng(2)
    cov = np.array([[1.0, 0.6], [0.6, 1.0]])
    hits = 0
    sims = 3000
    for _ in range(sims):
        x = rng.multivariate_normal([0, 0], cov, size=9)
        hits += conditioning.condition(x[:8], x[8]).accepted
    assert 0.93 <= hits / sims <= 0.97


def test_too_few_replicates_or_no_spread_never_accept_by_default():
    assert not conditioning.condition(np.zeros((3, 2)) + [[0.1, 0.2], [0.2, 0.1], [0.15, 0.15]], [0.15, 0.15]).accepted
    flat = np.tile([0.6, 0.6], (10, 1))
    assert not conditioning.condition(flat, [0.61, 0.6]).accepted
    assert conditioning.condition(flat, [0.6, 0.6]).accepted


# --------------------------------------------------------------------------- robust or world-dependent


def test_ninety_percent_agreement_is_robust_less_depends_on_the_world():
    x = np.linspace(0, 1, 20)[:, None]
    robust = verdicts.robustness(["supported"] * 18 + ["not robust"] * 2, x, ["k"])
    assert robust["robust"] and robust["verdict"] == "supported" and robust["shares"]["supported"] == 0.9
    split = verdicts.robustness(["supported"] * 17 + ["not robust"] * 3, x, ["k"])
    assert not split["robust"] and split["verdict"] == verdicts.DEPENDS
    assert list(split["shares"]) == ["supported", "not robust"]


def test_the_deciding_knob_is_the_one_that_separates_the_verdicts():
    rng = np.random.default_rng(3)
    x = rng.uniform(size=(40, 3))
    labels = ["supported" if v > 0.6 else "not robust" for v in x[:, 1]]
    out = verdicts.robustness(labels, x, ["noise_a", "amplitude", "noise_b"])
    assert out["verdict"] == verdicts.DEPENDS and out["deciding_knob"] == "amplitude"
    assert out["split"]["knob"] == "amplitude" and abs(out["split"]["threshold"] - 0.6) < 0.1
    assert out["split"]["above"] == "supported" and out["split"]["below"] == "not robust"
    assert out["tree_accuracy"] == 1.0


# --------------------------------------------------------------------------- the whole multiverse


SPECS = [
    {"id": "t3_gmm", "metric": "silhouette_train", "rule": "predictive", "evidence": "conditioning",
     "paper_value": 0.6244},
    {"id": "t3_base", "metric": "baseline_silhouette_train", "rule": "predictive", "evidence": "conditioning",
     "paper_value": 0.6081},
    {"id": "t4_gmm", "metric": "silhouette_test", "rule": "predictive", "evidence": "measured", "paper_value": 0.70},
    {"id": "t4_beats", "metric": "silhouette_test", "rule": "greater", "evidence": "measured",
     "compare_to": "baseline_silhouette_test", "margin_from": ["t4_gmm", "t3_base"]},
]


def _world(index, centre_train, effect, rng, n=20, knobs=None):
    reps = []
    for _ in range(n):
        t = rng.normal(centre_train, 0.02)
        b = rng.normal(centre_train - 0.015, 0.02)
        s = rng.normal(0.68, 0.02)
        reps.append({"silhouette_train": t, "baseline_silhouette_train": b, "silhouette_test": s,
                     "baseline_silhouette_test": s - effect + rng.normal(0, 0.005)})
    return {"index": index, "knobs": knobs or {"k": float(index)}, "status": "run", "replicates": reps}


def test_judge_multiverse_uses_only_accepted_worlds_and_names_the_deciding_knob():
    rng = np.random.default_rng(4)
    worlds = []
    for i in range(12):
        amp = i / 11
        # worlds 0-9 make Table III plausible; 10, 11 do not (their training silhouette is 0.8)
        centre = 0.62 if i < 10 else 0.80
        worlds.append(_world(i, centre, 0.03 if amp > 0.45 else 0.0, rng, knobs={"noise": float(rng.uniform()),
                                                                                  "amp": amp}))
    worlds.append({"index": 12, "knobs": {"noise": 0.5, "amp": 0.5}, "status": "screened out"})
    out = verdicts.judge_multiverse(SPECS, worlds, ["noise", "amp"])
    c = out["counts"]
    assert (c["worlds"], c["run"], c["accepted"], c["rejected"], c["screened_out"]) == (13, 12, 10, 2, 1)
    assert c["pooled_replicates"] == 200
    assert [w["accepted"] for w in out["worlds"]] == [True] * 10 + [False] * 3
    by_id = {e["id"]: e for e in out["claims"]}
    assert by_id["t3_gmm"]["class"] == "conditioning" and "across_worlds" not in by_id["t3_gmm"]
    assert by_id["t3_gmm"]["pooled"]["verdict"] == "not applicable"
    beats = by_id["t4_beats"]["across_worlds"]
    assert beats["n_worlds"] == 10 and beats["verdict"] == verdicts.DEPENDS and beats["deciding_knob"] == "amp"
    assert beats["shares"] == {"equivalent": 0.5, "supported": 0.5}
    assert (beats["split"]["below"], beats["split"]["above"]) == ("equivalent", "supported")
    assert by_id["t4_gmm"]["across_worlds"]["robust"]
    assert by_id["t4_gmm"]["pooled"]["n"] == 200


def test_a_multiverse_without_conditioning_claims_is_refused():
    specs = [dict(s, evidence="measured") for s in SPECS]
    with pytest.raises(ConfigError, match="conditioning"):
        verdicts.judge_multiverse(specs, [], ["k"])


# --------------------------------------------------------------------------- the command


def test_bad_multiverse_input_is_one_line_and_exit_2_before_any_work(tmp_path):
    from conftest import run_cli

    for args, says in [(["name=nope"], "conf/multiverse/nope.yaml"),
                       ([], "needs name=NAME"),
                       (["name=tiny", "multiverse.n_worlds=1"], "n_worlds"),
                       (["name=tiny", "multiverse.knobs.0.low=abc"], "low")]:
        done = run_cli("multiverse", *args, f"hydra.sweep.dir={tmp_path / 'sweep'}")
        assert done.returncode == 2, (args, done.stderr)
        lines = [l for l in done.stderr.splitlines() if l.strip()]
        assert len(lines) == 1 and lines[0].startswith("repro multiverse: error:") and says in lines[0], lines
        assert "Traceback" not in done.stderr
    assert not (tmp_path / "sweep").exists()


TINY_DATA = ["data.synth.n_frames=60", "data.synth.splits.train_videos_per_gesture=6",
             "data.synth.splits.test_videos_per_gesture=2", "data.synth.splits.people_persons=6",
             "data.synth.splits.people_gestures_per_person=2", "data.min_valid_frames=20", "metrics.timing_repeats=1"]


@pytest.mark.slow
def test_repro_multiverse_runs_each_world_as_a_sweep_job_and_writes_the_record(tmp_path):
    import json

    import yaml

    from conftest import run_cli
    from repro.app.multiverse import load_multiverse

    sweep = tmp_path / "mv"
    done = run_cli("multiverse", "name=tiny", "tracking=none", *TINY_DATA, f"hydra.sweep.dir={sweep}")
    assert done.returncode == 0, done.stderr[-3000:]
    record = json.loads((sweep / "multiverse.json").read_text())
    cfg = load_multiverse("tiny")
    worlds = design.design(design.knobs_of(cfg), cfg.n_worlds, method=cfg.design, seed=cfg.design_seed)
    assert [w["knobs"] for w in record["worlds"]] == worlds
    assert record["counts"]["run"] == 3 and record["counts"]["failed"] == 0
    for w in record["worlds"]:  # each world ran with its own knobs, on the generator's defaults
        res = json.loads((Path(w["run_dir"]) / "results.json").read_text())
        splits = res["config"]["data"]["synth"]["splits"]
        assert splits["train_persons"] == int(w["knobs"]["train_persons"])
        half = (res["config"]["data"]["synth"]["persons"]["amplitude"]["high"] - 1.0)
        assert abs(half - 0.25 * w["knobs"]["variability"]) < 1e-5
        assert res["config"]["data"]["calibrated_claims"] == [] and len(res["replicates"]) == 5
        assert w["accepted"] == (w["conditioning"]["p_value"] is not None and w["conditioning"]["p_value"] > 0.05)
    claims = {c["id"]: c for c in record["claims"]}
    assert claims["table3_silhouette_proposed"]["class"] == "conditioning"
    assert claims["fig4_wave_axes"]["class"] == "by construction"  # synthetic worlds: the axis claims are not evidence
    acc = claims["table4_silhouette_proposed"]["across_worlds"]
    assert acc["n_worlds"] == record["counts"]["accepted"] and abs(sum(acc["shares"].values()) - 1) < 1e-9
    assert claims["table4_silhouette_proposed"]["pooled"]["n"] == 5 * record["counts"]["accepted"]
    summary = (sweep / "summary.csv").read_text()
    assert summary.count("\n") >= 4
    assert all("data.synth={" in " ".join(yaml.safe_load((sweep / str(i) / ".hydra" / "overrides.yaml").read_text()))
               for i in range(3))
    # a rerun resumes in place: nothing recomputed, the same record
    stamps = [(sweep / str(i) / "results.json").stat().st_mtime_ns for i in range(3)]
    again = run_cli("multiverse", "name=tiny", "tracking=none", *TINY_DATA, f"hydra.sweep.dir={sweep}")
    assert again.returncode == 0, again.stderr[-3000:]
    record2 = json.loads((sweep / "multiverse.json").read_text())
    assert [w["verdicts"] for w in record2["worlds"]] == [w["verdicts"] for w in record["worlds"]]
    assert [(sweep / str(i) / "results.json").stat().st_mtime_ns for i in range(3)] == stamps


# --------------------------------------------------------------------------- the report section


def test_the_report_section_answers_per_claim_and_draws_a_specification_curve():
    from repro.app.report.multiverse import multiverse_section, summary_table

    rng = np.random.default_rng(4)
    worlds = [_world(i, 0.62 if i < 10 else 0.80, 0.03 if i / 11 > 0.45 else 0.0, rng,
                     knobs={"noise": float(rng.uniform()), "amp": i / 11}) for i in range(12)]
    body = verdicts.judge_multiverse(SPECS, worlds, ["noise", "amp"])
    record = {**body, "name": "t", "rule": "r", "screening": {"status": "not screened", "reason": "no real hands"},
              "cost": {"seconds_per_world_cell_median": 1.5, "cells_timed": 12, "sweep_wall_s": 30.0},
              "design": {"method": "sobol", "seed": 0, "n_worlds": 12, "n_seeds": 20, "first_seed": 1000,
                         "knobs": [{"name": "noise", "target": "difficulty", "low": 0.0, "high": 1.0},
                                   {"name": "amp", "target": "persons.amplitude", "low": 0.0, "high": 1.0,
                                    "scale": True}]}}
    table = summary_table(record)
    rows = {r[0].text: r for r in table.rows}
    assert set(rows) == {"t4_gmm", "t4_beats"}  # measured claims only: the conditioning ones are not rows
    assert rows["t4_beats"][2].text.startswith("depends on the world: amp")
    assert rows["t4_gmm"][2].text == "robust (100% of worlds): consistent"
    assert "equivalent 50%" in rows["t4_beats"][3].text
    assert "10 of 12 worlds accepted" in table.caption
    share = record["claims"][3]["pooled"]["share_at_margin"]  # t4_beats: the per-experiment reading
    assert 0 <= share <= 1 and f"probability {share:.2f}" in rows["t4_beats"][4].text
    section, figures = multiverse_section(record, one_world_below=True)
    assert [f.name for f in figures] == ["multiverse_t4_gmm", "multiverse_t4_beats"]
    assert all(f.png.startswith(b"\x89PNG") for f in figures)
    texts = " ".join(getattr(b, "text", "") for b in section.blocks)
    assert "No realism screening: no real hands" in texts and "ONE world" in texts


@pytest.mark.slow
def test_committed_multiverse_sample_rebuilds_from_its_own_snapshot(tmp_path):
    """reports/paper_tables/run/ holds the multiverse's record; rebuilding gives the committed report.md and figures."""
    import re
    import shutil

    from repro.app.report.build import build_report

    sample = Path(__file__).resolve().parents[1] / "reports" / "paper_tables"
    copy = tmp_path / "s"
    shutil.copytree(sample, copy, ignore=shutil.ignore_patterns("index.html"))
    build_report(copy / "run", copy)
    strip = lambda t: re.sub(r"Built at \S+", "", t)  # noqa: E731
    assert strip((copy / "report.md").read_text()) == strip((sample / "report.md").read_text())
    assert "worlds accepted by conditioning on Table III" in (sample / "report.md").read_text()
    for f in (sample / "figures").iterdir():
        assert (copy / "figures" / f.name).read_bytes() == f.read_bytes(), f.name
