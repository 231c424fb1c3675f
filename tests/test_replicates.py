"""repro.replicates: a reproduction is a set of seeds, judged on its distribution."""
from __future__ import annotations

import csv

import pytest

from conftest import SMALL, compose
from repro.errors import ConfigError
from repro.experiment import TIMING_METRICS
from repro.pipeline import run_pipeline
from repro.replicates import replicate_seeds, run_replicates, shifted


def _deterministic(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k not in TIMING_METRICS}


def test_reported_seeds_are_disjoint_from_the_calibration_seeds():
    cfg = compose("run", ["experiment=paper_tables"])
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
