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
    assert proc.returncode == 2 and "did you mean model.covariance_type?" in proc.stderr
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


# --------------------------------------------------------------------------- hydra.mode without a second compose


def _hydra_modes(config_names_and_overrides):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from conftest import CONF
    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return {(name, *ov): compose(name, list(ov), return_hydra_config=True).hydra.mode
                for name, *ov in config_names_and_overrides}


def test_no_project_config_sets_hydra_mode():
    """repro.app.hydra_mode answers hydra.mode = None without composing; Hydra's own composition
    agrees for the commands (every experiment: the slow test below)."""
    from conftest import CONF
    from repro.app.hydra_mode import conf_may_set_mode

    assert not conf_may_set_mode(str(CONF))
    assert set(_hydra_modes([("run",), ("generate",), ("calibrate",)]).values()) == {None}


def test_the_mode_check_sees_a_config_that_could_set_hydra_mode(tmp_path):
    from repro.app.hydra_mode import conf_may_set_mode

    (tmp_path / "eval").mkdir()
    (tmp_path / "eval" / "lopo.yaml").write_text("mode: lopo\n")  # a group's own `mode` key
    assert not conf_may_set_mode(str(tmp_path))
    (tmp_path / "as_sweep.yaml").write_text("# @package _global_\nhydra:\n  mode: MULTIRUN\n")
    conf_may_set_mode.cache_clear()
    assert conf_may_set_mode(str(tmp_path))


@pytest.mark.slow
def test_a_config_or_override_that_sets_hydra_mode_still_switches_it(tmp_path):
    """Where a config file sets hydra.mode, Hydra composes to read it, as without the shortcut;
    so does an override naming it; and no experiment of the project sets it."""
    import shutil

    from conftest import CONF

    experiments = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
    assert set(_hydra_modes([("run", f"experiment={e}") for e in experiments]).values()) == {None}
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    (conf / "experiment" / "as_sweep.yaml").write_text(
        "# @package _global_\nexperiment: as_sweep\nhydra:\n  mode: MULTIRUN\n")
    small = [*SMALL, "tracking=none", "hydra/launcher=basic"]
    by_config = run_cli("run", *small, "experiment=as_sweep", "seed=0,1",
                        f"hydra.sweep.dir={tmp_path / 'by_config'}", env={"REPRO_CONF_DIR": str(conf)})
    assert by_config.returncode == 0, by_config.stderr[-2000:]
    assert sorted(p.name for p in (tmp_path / "by_config").iterdir() if p.is_dir()) == ["0", "1"]
    by_override = run_cli("run", *small, "hydra.mode=MULTIRUN", "seed=2,3", f"hydra.sweep.dir={tmp_path / 'by_override'}")
    assert by_override.returncode == 0, by_override.stderr[-2000:]
    assert sorted(p.name for p in (tmp_path / "by_override").iterdir() if p.is_dir()) == ["0", "1"]
