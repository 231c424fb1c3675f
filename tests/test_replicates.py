"""repro.run.replicates: a reproduction is a set of seeds, judged on its distribution."""
from __future__ import annotations

import csv

import pytest

from conftest import SMALL, compose
from repro.errors import ConfigError
from repro.run.experiment import TIMING_METRICS
from repro.run.pipeline import run_pipeline
from repro.run.replicates import replicate_seeds, run_replicates, shifted


def _deterministic(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k not in TIMING_METRICS}


def test_reported_seeds_are_disjoint_from_the_calibration_seeds():
    # the reproduction rests on no calibrated preset; run on one, its seeds avoid the calibration's
    assert compose("run", ["experiment=paper_tables"]).data.calibration_seeds == []
    cfg = compose("run", ["experiment=paper_tables", "data=paper_calibrated"])
    seeds = replicate_seeds(cfg)
    assert len(seeds) >= 20 and cfg.data.calibration_seeds  # the preset records its calibration
    assert not set(seeds) & set(cfg.data.calibration_seeds)
    # and the calibration command measures exactly the seeds the preset records
    assert compose("calibrate").calibrate.seeds == cfg.data.calibration_seeds


@pytest.mark.parametrize("overrides", [["seed=6"], ["seed=0", "eval.n_seeds=1"], ["seed=7", "eval.n_seeds=20"]])
def test_a_calibration_seed_is_refused_before_any_work(overrides, tmp_path):
    cfg = compose("run", SMALL + ["data=paper_calibrated", *overrides])
    with pytest.raises(ConfigError, match="calibrate"):
        run_pipeline(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_seed_range_and_count_are_checked():
    with pytest.raises(ConfigError, match="n_seeds"):
        replicate_seeds(compose("run", ["eval.n_seeds=0"]))
    with pytest.raises(ConfigError, match="must lie in"):
        replicate_seeds(compose("run", [f"seed={2**32 - 2}", "eval.n_seeds=3"]))


def test_replicate_shifts_every_seed_of_the_run():
    cfg = compose("run", ["seed=10", "model.random_state=3"])
    rep = shifted(cfg, 5)
    assert (rep.seed, rep.model.random_state, rep.baseline.seed) == (15, 8, 15)


@pytest.fixture(scope="module")
def three_replicates(tmp_path_factory):
    """A run of seed 40 with 3 replicates, serially: (config, results, run directory)."""
    cfg = compose("run", SMALL + ["seed=40", "eval.n_seeds=3", "eval.workers=1", "notes.enabled=false"])
    out = tmp_path_factory.mktemp("replicates") / "three"
    return cfg, run_pipeline(cfg, out), out


def test_replicates_in_worker_processes_are_the_serial_ones(three_replicates):
    """The metrics of a replicate do not depend on the number of worker processes."""
    cfg, results, _ = three_replicates
    parallel = run_replicates(cfg, [40, 41, 42], workers=2)
    assert [_deterministic(r["metrics"]) for r in parallel] == [_deterministic(r["metrics"]) for r in results["replicates"][1:]]


def test_replicates_are_the_runs_of_their_seeds(three_replicates, tmp_path):
    """Replicate seed s gives bit-identical metrics to a single run with seed s; claims are
    judged over all replicates; replicates.csv has one row each."""
    _, results, three = three_replicates
    reps = results["replicates"]
    assert [r["seed"] for r in reps] == [40, 41, 42]
    single = run_pipeline(compose("run", SMALL + ["seed=41", "notes.enabled=false"]), tmp_path / "one")
    assert _deterministic(reps[1]["metrics"]) == _deterministic(single["metrics"])
    assert reps[0]["metrics"]["silhouette_train"] != reps[1]["metrics"]["silhouette_train"]
    within = next(c for c in results["claims"] if c["id"] == "table4_silhouette_proposed")
    assert within["n"] == 3 and within["values"] == [r["metrics"]["silhouette_test"] for r in reps]
    assert within["verdict"] == "inconclusive" and "5 needed" in within["reason"]  # 3 < min_replicates
    with open(three / "replicates.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["seed"]) for r in rows] == [40, 41, 42]
    assert not (tmp_path / "one" / "replicates.csv").exists()


# --------------------------------------------------------------------------- the real-time protocol


def test_the_default_real_time_split_is_the_papers_fifty_people_tested_once():
    """Each replicate is the paper's real-time test: 50 persons, one test each (gestures cycling),
    not 50 persons x 4 gestures; the old protocol stays one override away."""
    from repro.synth.generate import plan_videos

    cfg = compose("run", [])
    plan = plan_videos(cfg.data.synth, cfg.data.gestures)
    people = plan[plan["split"] == "people"]
    assert len(people) == 50 and people["person_id"].nunique() == 50
    assert sorted(people.groupby("gesture").size()) == [12, 12, 13, 13]
    old = compose("run", ["data.synth.splits.people_gestures_per_person=4"])
    people = plan_videos(old.data.synth, old.data.gestures).query("split == 'people'")
    assert len(people) == 200 and people["person_id"].nunique() == 50


def _count(k, n, persons, paper=48):
    from repro.claims import judge_claims

    spec = {"id": "rt", "metric": "accuracy_people", "rule": "proportion", "paper_successes": paper,
            "paper_trials": 50, "successes_metric": "k", "trials_metric": "n", "units_metric": "persons"}
    (v,) = judge_claims([spec], [{"k": a, "n": b, "persons": c} for a, b, c in zip(k, n, persons)])
    return v


def test_a_count_claim_states_whether_each_replicate_is_the_papers_protocol():
    paper = _count([48, 47, 50, 46, 49, 48, 45, 50, 47, 49], [50] * 10, [50] * 10)
    assert paper["details"]["protocol"]["paper_protocol"] is True
    assert "50 persons x 1 tests: the paper's protocol" in paper["reason"]
    old = _count([192, 188, 199, 185, 196, 190, 180, 198, 187, 194], [200] * 10, [50] * 10)
    assert old["details"]["protocol"] == {"persons": [50], "tests_per_person": [4.0], "paper_protocol": False,
                                          "text": old["details"]["protocol"]["text"]}
    assert "not the paper's protocol" in old["reason"] and "clustered" in old["reason"]


def test_fifty_test_replicates_give_the_beta_binomial_interval_of_their_own_spread():
    """Constructed 50-test replicates whose counts vary far beyond binomial noise (sd of the rate
    0.066 against 0.029): the beta-binomial's 50-test predictive interval is wider than the pooled
    binomial's and keeps 42 of 50 inside, which the binomial would call inconsistent."""
    k = [50, 44, 49, 41, 48, 50, 43, 47, 50, 39, 46, 49, 50, 42, 48, 45, 50, 47, 44, 49]
    v = _count(k, [50] * 20, [50] * 20, paper=42)
    d = v["details"]
    assert d["count_check"]["fit"]["method"] == "maximum likelihood"
    lo, hi = d["predictive_interval"]
    blo, bhi = d["binomial_predictive_interval"]
    assert lo < blo and lo <= 42 < blo
    assert v["verdict"] == "consistent"
    homogeneous = _count([48, 47, 48, 49, 47, 48, 48, 47, 49, 48] * 2, [50] * 20, [50] * 20, paper=42)
    assert homogeneous["verdict"] == "inconsistent"
