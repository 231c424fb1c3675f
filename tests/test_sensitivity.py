"""repro.app.sensitivity: verdicts rerun under each interpretation's alternative reading."""
from __future__ import annotations

import json
import shutil

from conftest import SMALL, run_cli
from repro.app.report.build import build_report
from repro.app.sensitivity import changed_verdicts, measure_sensitivity


def test_changed_verdicts_lists_measured_claims_only():
    base = [{"id": "a", "class": "measured", "verdict": "reproduced"},
            {"id": "b", "class": "by construction", "verdict": "not applicable"},
            {"id": "c", "class": "measured", "verdict": "inconclusive"},
            {"id": "d", "class": "measured", "verdict": "inconclusive"}]
    other = [{"id": "a", "verdict": "contradicted"}, {"id": "b", "verdict": "reproduced"},
             {"id": "c", "verdict": "inconclusive"}, {"id": "d", "verdict": "not applicable", "check": "not measured"}]
    assert changed_verdicts(base, other) == [{"id": "a", "from": "reproduced", "to": "contradicted"}]


def test_sensitivity_reruns_the_run_and_the_report_shows_it(tmp_path):
    run = tmp_path / "run"
    done = run_cli("run", *SMALL, "seed=300", "eval.n_seeds=2", "tracking=none", "notes.enabled=false",
                   f"cache.dir={tmp_path / 'cache'}", f"hydra.run.dir={run}")
    assert done.returncode == 0, done.stderr
    out = measure_sensitivity(run, only=["em_restarts"])
    entry = out["interpretations"]["em_restarts"]
    assert entry["overrides"] == ["model.n_init=1"] and entry["n_replicates"] == 2
    claims = json.loads((run / "results.json").read_text())["claims"]
    assert set(entry["verdicts"]) == {c["id"] for c in claims}
    assert json.loads((run / "sensitivity.json").read_text()) == out
    text = build_report(run, tmp_path / "report").read_text()
    assert "model.n_init=1" in text and "rerun over 2 replicates" in text


def test_alternatives_share_the_runs_stage_cache(tmp_path):
    """Two readings that change only the features share one dataset: the first alternative
    generates it into the run's cache (emptied after the run), the second reads it back."""
    run, cache_dir = tmp_path / "run", tmp_path / "cache"
    done = run_cli("run", *SMALL, "seed=301", "tracking=none", "notes.enabled=false",
                   f"cache.dir={cache_dir}", f"hydra.run.dir={run}")
    assert done.returncode == 0, done.stderr
    shutil.rmtree(cache_dir)
    out = measure_sensitivity(run, only=["z_convention", "normalisation_zscore"])["interpretations"]
    first, second = out["z_convention"]["cache_hits"], out["normalisation_zscore"]["cache_hits"]
    assert first["data"] is False and second["data"] is True
    assert second["features"] is False  # its own features: features.normalise differs
    assert (cache_dir / "data").is_dir()
