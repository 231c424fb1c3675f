"""The run manifest: one list of a run's files, written by the pipeline, copied by resume."""
from __future__ import annotations

import dataclasses
import json

import pytest

from repro.run.manifest import JOB_FILE, REQUIRED_FILES, RESULTS_FILE, RUN_FILES, SILHOUETTE_SAMPLES_FILE, present_files
from repro.app.jobs import run_job


def _files(d):
    return sorted(p.name for p in d.iterdir() if p.is_file())


@pytest.mark.parametrize("extra", [(), ("eval=lopo",)])
def test_a_resumed_job_directory_has_exactly_the_files_of_a_fresh_one(small_run_config, tmp_path, extra):
    cfg = small_run_config("tracking=none", *extra)
    cfg = dataclasses.replace(cfg, cache=dataclasses.replace(cfg.cache, dir=str(tmp_path / "cache")))
    fresh = run_job(cfg, tmp_path / "fresh", overrides=[], multirun=True, job_num=0)
    resumed = run_job(cfg, tmp_path / "resumed", overrides=[], multirun=True, job_num=0)
    assert (fresh["status"], resumed["status"]) == ("ok", "skipped")
    assert _files(tmp_path / "resumed") == _files(tmp_path / "fresh")
    assert SILHOUETTE_SAMPLES_FILE in _files(tmp_path / "resumed")  # the file resume used to lose
    assert ("lopo.csv" in _files(tmp_path / "resumed")) == bool(extra)
    for name in present_files(tmp_path / "fresh"):
        assert (tmp_path / "resumed" / name).read_bytes() == (tmp_path / "fresh" / name).read_bytes(), name
    assert json.loads((tmp_path / "resumed" / JOB_FILE).read_text())["reused_from"] == str(tmp_path / "fresh")


def test_a_rerun_without_notes_leaves_no_stale_optional_file(small_run_config, tmp_path):
    from repro.run.pipeline import run_pipeline

    run_pipeline(small_run_config("eval=lopo"), tmp_path)
    assert {SILHOUETTE_SAMPLES_FILE, "lopo.csv"} <= set(_files(tmp_path))
    run_pipeline(small_run_config("notes.enabled=false"), tmp_path)
    assert present_files(tmp_path) == list(REQUIRED_FILES)


def test_results_json_is_the_last_file_of_the_manifest():
    names = [f.name for f in RUN_FILES]
    assert names[-1] == RESULTS_FILE and len(set(names)) == len(names)
