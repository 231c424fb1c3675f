"""The `repro` command as a user runs it (subprocesses, real Hydra)."""
from __future__ import annotations

import json

import pytest

from conftest import SMALL, run_cli


def test_top_level_help_and_unknown_command():
    ok = run_cli("--help")
    assert ok.returncode == 0 and "generate" in ok.stdout and "run" in ok.stdout
    bad = run_cli("frobnicate")
    assert bad.returncode == 2 and "unknown command 'frobnicate'" in bad.stderr


def test_hydra_help_and_cfg_job():
    shown = run_cli("generate", "--cfg", "job")
    assert shown.returncode == 0
    assert "n_frames: 150" in shown.stdout and "difficulty:" in shown.stdout
    helped = run_cli("run", "--help")
    assert helped.returncode == 0 and "model" in helped.stdout


def test_typo_in_override_fails_at_compose_time(tmp_path):
    proc = run_cli("run", "model.covarance_type=full", f"hydra.run.dir={tmp_path}")
    assert proc.returncode != 0
    assert "covarance_type" in proc.stderr and "not in" in proc.stderr
    assert not (tmp_path / "results.json").exists()


def test_wrong_choice_fails_at_compose_time(tmp_path):
    proc = run_cli("run", "model.covariance_type=fulll", f"hydra.run.dir={tmp_path}")
    assert proc.returncode != 0 and "fulll" in proc.stderr


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen")
    proc = run_cli("generate", *SMALL[:-1], f"hydra.run.dir={out}")  # no metrics.* in generate
    assert proc.returncode == 0, proc.stderr
    return out


def test_generate_writes_table_and_manifest(generated):
    manifest = json.loads((generated / "manifest.json").read_text())
    assert (generated / manifest["table"]).is_file()
    assert manifest["n_videos"] == sum(sum(c.values()) for c in manifest["counts"].values())
    assert set(manifest["counts"]) == {"train", "test", "people"}
    assert len(manifest["dataset_sha256"]) == 64 and len(manifest["file_sha256"]) == 64
    assert manifest["generator"]["n_frames"] == 60


def test_run_on_an_imported_table(generated, tmp_path):
    table = generated / json.loads((generated / "manifest.json").read_text())["table"]
    proc = run_cli("run", "data=landmarks", f"data.path={table}", "data.min_valid_frames=20",
                   "metrics.timing_repeats=1", f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 0, proc.stderr
    results = json.loads((tmp_path / "results.json").read_text())
    manifest = json.loads((generated / "manifest.json").read_text())
    assert results["dataset_sha256"] == manifest["dataset_sha256"]


def test_bad_input_is_one_clear_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("video_id,person_id,gesture,frame,landmark,x,y,z\nv1,p1,wave,0,25,0,0,0\n")
    out = tmp_path / "out"
    proc = run_cli("run", "data=landmarks", f"data.path={bad}", f"hydra.run.dir={out}")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert f"{bad}: column 'landmark': expected values 0-20" in proc.stderr
    assert not (out / "results.json").exists()


def test_missing_data_path_is_a_clear_error(tmp_path):
    proc = run_cli("run", "data=landmarks", f"hydra.run.dir={tmp_path}")
    assert proc.returncode != 0 and "data.path" in proc.stderr and "Traceback" not in proc.stderr


def test_the_tracking_worker_is_prestarted_only_for_a_run_that_tracks(monkeypatch):
    from repro.app import cli, tracking_client

    started = []
    monkeypatch.setattr(tracking_client, "prestart", lambda: started.append("run"))
    monkeypatch.setattr(tracking_client, "prestart_sweep", lambda: started.append("sweep"))
    for args, kind in ((["seed=3"], ["run"]), (["-m", "seed=1,2"], ["sweep"]), (["--multirun", "seed=1,2"], ["sweep"]),
                       (["-m", "seed=1,2", "tracking=none"], []), (["tracking=none"], []),
                       (["tracking.enabled=false"], []), (["--cfg", "hydra"], []), (["--info"], []),
                       (["--hydra-help"], [])):
        started.clear()
        cli._prestart_tracking(args)
        assert started == kind, args
