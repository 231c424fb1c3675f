"""The estimate of a run's size (repro.config.budget): the counts it rests on are the generator's own,
it grows with every size field, and a config beyond the budget is refused naming the fields."""
from __future__ import annotations

from dataclasses import replace

import pytest

from repro.config.budget import DEFAULT_MEMORY_GIB, check_budget, estimate, synthetic_videos
from repro.config import BudgetConfig, GenerateConfig, RunConfig
from repro.errors import ConfigError
from repro.synth import SplitPlan
from repro.synth.generate import plan_videos


@pytest.mark.parametrize("splits", [SplitPlan(), SplitPlan(3, 7, 2, 0, 5, 3), SplitPlan(2, 1, 1, 3, 0, 4)])
def test_video_counts_are_the_generators_plan(splits):
    cfg = RunConfig()
    synth = replace(cfg.data.synth, splits=splits)
    plan = plan_videos(synth, cfg.data.gestures)
    counts = synthetic_videos(synth, len(cfg.data.gestures))
    assert counts == {split: int((plan["split"] == split).sum()) for split in ("train", "test", "people")}


def _sized(**synth):
    cfg = RunConfig()
    return replace(cfg, data=replace(cfg.data, synth=replace(cfg.data.synth, **synth)))


def test_memory_grows_with_frames_and_videos_and_concurrent_replicates():
    base = estimate(RunConfig())
    assert estimate(_sized(n_frames=300)).bytes == pytest.approx(2 * base.bytes, rel=1e-3)
    more = _sized(splits=replace(RunConfig().data.synth.splits, train_videos_per_gesture=40))
    assert estimate(more).bytes > base.bytes
    two = replace(RunConfig(), eval=replace(RunConfig().eval, n_seeds=2, workers=2))
    assert estimate(two).bytes == pytest.approx(2 * base.bytes)
    assert estimate(two).operations == pytest.approx(2 * base.operations)


def test_work_grows_with_timing_repeats_and_em_iterations():
    cfg = RunConfig()
    base = estimate(cfg).operations
    assert estimate(replace(cfg, metrics=replace(cfg.metrics, timing_repeats=500))).operations > 5 * base
    assert estimate(replace(cfg, model=replace(cfg.model, max_iter=10**6))).operations > 1000 * base


def test_the_default_run_is_far_inside_the_budget_and_a_huge_one_is_refused_naming_its_field():
    est = check_budget(RunConfig())
    assert est.bytes < DEFAULT_MEMORY_GIB * 2**30 / 100
    with pytest.raises(ConfigError, match=r"^data\.synth\.n_frames=200000: .* GiB .*budget\.memory_gib=8"):
        check_budget(_sized(n_frames=200000))
    big = replace(_sized(n_frames=200000), budget=BudgetConfig(memory_gib=1000.0))
    assert check_budget(big) is not None  # the budget is the user's to raise


def test_generate_is_estimated_without_a_model_or_metrics():
    est = estimate(GenerateConfig())
    assert est is not None and "metrics.timing_repeats" not in est.fields
    with pytest.raises(ConfigError, match="n_frames=1000000000"):
        check_budget(replace(GenerateConfig(), data=_sized(n_frames=10**9).data))


def test_imported_data_are_not_estimated():
    from repro.config import DataSource

    cfg = RunConfig()
    assert estimate(replace(cfg, data=replace(cfg.data, source=DataSource.landmarks, path="t.csv"))) is None
