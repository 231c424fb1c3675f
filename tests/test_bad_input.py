"""Bad input through the real command line: one probe per row, as a careless or hostile user
would try it (issue 11).

Every probe runs the installed ``repro`` in a subprocess on a small table (or clip set, cache
directory, MLflow store) made here, and checks what a user sees and what is left behind:

* the exit status (0 for input that must be accepted, 2 for input that must be refused);
* for a refusal, exactly one ``repro <command>: error: ...`` line on stderr (Hydra's own
  timestamped log lines aside), naming the offending file and column or key, and no traceback;
* no stray artefacts: a refused run leaves only its error record (``error.txt``, ``job.json``,
  ``run.log``) and writes no cache entry.

The frame-index probes also measure the child's peak memory (the rusage ``os.wait4`` returns
for that one process, see tests/warm_repro.py): a table of a megabyte must never cost 500 MB, whatever value a row
holds. The time target (< 5 s) is measured in ``benchmarks/bad_input.py``.
"""
from __future__ import annotations

import csv
import gzip
import json
import os
import re
import shutil
import sqlite3
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import pandas as pd
import pytest

import warm_repro

from repro.store.cache import StageCache
from repro.data.table import to_long
from repro.synth import GeneratorConfig, SplitPlan, generate

ROOT = Path(__file__).resolve().parents[1]
ERROR_RECORD = {"error.txt", "job.json", "run.log", "generate.log", ".hydra"}
"""Everything a refused run may leave in its run directory (Hydra writes `<command>.log`)."""
MAX_RSS_MB = 500


# --------------------------------------------------------------------------- running repro


@dataclass
class Outcome:
    returncode: int
    stderr: str
    max_rss_mb: float

    def messages(self) -> list[str]:
        """stderr without Hydra's timestamped log lines (``[2026-12-16 15:13:50,988][...]``)."""
        return [line for line in self.stderr.splitlines() if line.strip() and not line.startswith("[20")]


def run_repro(*args: str, env: dict[str, str], cwd: Path = ROOT, timeout: float = 300) -> Outcome:
    """Run ``repro ARGS``; exit status, stderr, and the peak resident memory of that process
    (``os.wait4`` of the child itself, see tests/warm_repro.py)."""
    try:
        done = warm_repro.run_repro(*args, cwd=cwd, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"repro {' '.join(args)} did not end within {timeout} s")
    return Outcome(done.returncode, done.stderr, done.max_rss_kib / 1024)


def assert_refused(out: Outcome, command: str, *needles: str) -> str:
    """Exit 2, one error line naming every needle, no traceback; returns the line."""
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    lines = out.messages()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"repro {command}: error: "), lines[0]
    for needle in needles:
        assert re.search(needle, lines[0]), (needle, lines[0])
    return lines[0]


def assert_no_artefacts(run_dir: Path, cache_dir: Path) -> None:
    left = {p.name for p in run_dir.iterdir()} if run_dir.exists() else set()
    assert left <= ERROR_RECORD, left
    assert StageCache(cache_dir).info()["entries"] == 0


# --------------------------------------------------------------------------- inputs


@pytest.fixture(scope="module")
def long_table() -> pd.DataFrame:
    """A valid long table: 16 videos x 40 frames, every split and gesture (dropouts included)."""
    cfg = GeneratorConfig(n_frames=40, splits=SplitPlan(
        train_persons=2, train_videos_per_gesture=2, test_persons=1, test_videos_per_gesture=1, people_persons=1,
        people_gestures_per_person=4))
    return to_long(generate(cfg, seed=7)).dropna(subset=["x"]).reset_index(drop=True)


def _csv(df: pd.DataFrame, path: Path, **kwargs) -> Path:
    df.to_csv(path, index=False, **kwargs)
    return path


def _megabyte_table(long: pd.DataFrame) -> pd.DataFrame:
    """The table twice over under other video ids: ~1.7 MB of CSV, like the issue's 1.6 MB."""
    twin = long.assign(video_id=long["video_id"] + "-b")
    return pd.concat([long, twin], ignore_index=True)


def _with_frame(long: pd.DataFrame, frame: int) -> pd.DataFrame:
    big = _megabyte_table(long)
    row = big.iloc[[0]].assign(frame=frame, landmark=0)
    return pd.concat([big, row], ignore_index=True)


def _with(long: pd.DataFrame, column: str, value, rows=slice(0, 1)) -> pd.DataFrame:
    bad = long.copy()
    bad[column] = bad[column].astype(object)
    bad.loc[bad.index[rows], column] = value
    return bad


def _rename_person(long: pd.DataFrame, old_new: dict[str, str]) -> pd.DataFrame:
    return long.assign(person_id=long["person_id"].replace(old_new))


def _truncated_gzip(long: pd.DataFrame, path: Path) -> Path:
    data = gzip.compress(long.to_csv(index=False).encode())
    path = path.with_suffix(".csv.gz")
    path.write_bytes(data[: len(data) // 2])
    return path


def _bom(long: pd.DataFrame, path: Path) -> Path:
    path.write_text("\ufeff" + long.to_csv(index=False), encoding="utf-8")
    return path


# id -> (writes the probe file from the valid long table, accepted?, needles of the error line).
# A needle is a regular expression; "{path}" stands for the probe file.
TABLE_PROBES: dict[str, tuple[Callable[[pd.DataFrame, Path], Path], bool, tuple[str, ...]]] = {
    # The OK probes: input a user will produce that must be read as meant.
    "crlf_line_ends": (lambda t, p: _csv(t, p, lineterminator="\r\n"), True, ()),
    "utf8_bom": (_bom, True, ()),
    "quoted_fields": (lambda t, p: _csv(t, p, quoting=csv.QUOTE_ALL), True, ()),
    "ids_NA_and_null": (
        lambda t, p: _csv(_rename_person(t, {"P0000": "NA", "P0001": "null", "P0002": "None"}), p), True, ()),
    # ... and the ones that must be refused, naming the file and what is wrong.
    "semicolon_separated": (lambda t, p: _csv(t, p, sep=";"), False, ("{path}", "missing column")),
    "decimal_comma": (lambda t, p: _csv(t, p, decimal=","), False, ("{path}", "column 'x'", "expected numbers")),
    "truncated_gzip": (_truncated_gzip, False, ("{path}", "not a readable CSV")),
    "duplicate_rows": (lambda t, p: _csv(pd.concat([t, t.iloc[[5]]]), p), False, ("{path}", "duplicate row")),
    # Issue 11, defect 7: a huge coordinate is named by file and column.
    "coordinate_1e200": (lambda t, p: _csv(_with(t, "x", 1e200), p), False, ("{path}", "column 'x'", "1e\\+200")),
    "coordinate_-1e200": (lambda t, p: _csv(_with(t, "z", -1e200), p), False, ("{path}", "column 'z'")),
    # Issue 11, defect 4: frame indices bounded by the data, not trusted from it.
    "frame_300000": (lambda t, p: _csv(_with_frame(t, 300_000), p), False, ("{path}", "column 'frame'", "300000")),
    "frame_1e9": (lambda t, p: _csv(_with_frame(t, 10**9), p), False, ("{path}", "column 'frame'", "1000000000")),
    "frame_1e300": (lambda t, p: _csv(_with(_megabyte_table(t), "frame", "1e300"), p), False,
                    ("{path}", "column 'frame'")),
    "frame_sparse_5000": (lambda t, p: _csv(_with_frame(t, 5000), p), False,
                          ("{path}", "column 'frame'", "too sparse", "5000")),
}


@pytest.mark.parametrize("probe", list(TABLE_PROBES))
def test_table_probe(probe, long_table, tmp_path):
    write, accepted, needles = TABLE_PROBES[probe]
    path = write(long_table, tmp_path / f"{probe}.csv")
    run_dir, cache = tmp_path / "run", tmp_path / "cache"
    out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking=none", f"hydra.run.dir={run_dir}",
                    "metrics.timing_repeats=1", env={"REPRO_CACHE_DIR": str(cache)})
    if accepted:
        assert out.returncode == 0, out.stderr
        assert "Traceback" not in out.stderr
        results = json.loads((run_dir / "results.json").read_text())
        assert results["metrics"], "a complete run writes its metrics"
    else:
        assert_refused(out, "run", *(n.replace("{path}", re.escape(str(path))) for n in needles))
        assert_no_artefacts(run_dir, cache)
    if probe.startswith("frame_"):
        assert out.max_rss_mb < MAX_RSS_MB, f"{probe}: peak memory {out.max_rss_mb:.0f} MB"


def test_ids_named_NA_and_null_stay_distinct_persons(long_table, tmp_path):
    """Defect 7: pandas' default NA strings would turn these person ids into missing values."""
    from repro.data.table import read_table

    path = _csv(_rename_person(long_table, {"P0000": "NA", "P0001": "null"}), tmp_path / "t.csv")
    data = read_table(path, min_valid_frames=1)
    assert {"NA", "null"} <= set(data.meta["person_id"])
    assert data.meta["person_id"].map(type).eq(str).all()


# --------------------------------------------------------------------------- video sidecars


def test_sidecar_gesture_outside_the_vocabulary_is_refused(tmp_path):
    """Defect 2: a clip labelled 'clap' used to become a fifth class (every wave predicted clap)."""
    from video_helpers import copy_of

    clips = copy_of("tiny", tmp_path)
    sidecar = sorted(clips.glob("*.clip.json"))[-1]
    obj = json.loads(sidecar.read_text())
    obj["gesture"] = "clap"
    sidecar.write_text(json.dumps(obj))
    run_dir, cache = tmp_path / "run", tmp_path / "cache"
    out = run_repro("run", "data=video", f"data.path={clips}", "video.backend=marker", "video.progress=false",
                    "tracking=none", f"hydra.run.dir={run_dir}", env={"REPRO_CACHE_DIR": str(cache)})
    assert_refused(out, "run", re.escape(str(sidecar)), "'clap'", re.escape("['wave', 'pick', 'stack', 'push']"))
    assert_no_artefacts(run_dir, cache)


# --------------------------------------------------------------------------- cache clear


def test_cache_clear_on_a_project_directory_removes_only_cache_entries(tmp_path):
    """Defect 1: `repro cache clear --dir .` in a project root deleted data/ and outputs/."""
    cache = StageCache(tmp_path)
    from repro.store.cache import CacheEntry
    import numpy as np

    keys = {stage: cache.key(stage, {"probe": stage}) for stage in ("data", "model", "run")}
    for stage, key in keys.items():
        cache.store(stage, key, CacheEntry(arrays={"a": np.arange(3)}, data={"stage": stage}))
    # What a project root holds beside them, in folders named like stages and not.
    precious = {
        "data/reference/landmarks.csv.gz": "committed data",
        "data/ab/cdef/manifest.json": '{"stage": "data", "key": "cdef"}',  # shaped like an entry, is not one
        "outputs/run/2026-12-16/results.json": "{}",
        "run/notes.txt": "mine",
        "model/" + "e" * 2 + "/" + "e" * 64 + "/manifest.json": '{"stage": "data"}',  # names another stage
        "src/repro/__init__.py": "",
        "README.md": "readme",
    }
    for rel, text in precious.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)

    out = run_repro("cache", "clear", "--dir", str(tmp_path), env={})
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    for stage, key in keys.items():
        assert not cache.path(stage, key).exists(), stage
    for rel, text in precious.items():
        assert (tmp_path / rel).read_text() == text, rel
    # What was kept is listed (the first few of them, by path relative to the cache root).
    assert "kept" in out.stderr and "outputs" in out.stderr and "data/reference" in out.stderr


# --------------------------------------------------------------------------- MLflow store


def _half_migrated(template: Path, dest: Path, *, with_run: bool) -> Path:
    """A copy of a migrated store set back to an older schema revision (as an interrupted
    migration leaves it: later tables present, the revision not yet bumped)."""
    from mlflow.store.db.utils import _get_alembic_config
    from alembic.script import ScriptDirectory

    shutil.copyfile(template, dest)
    if with_run:
        from mlflow import MlflowClient

        client = MlflowClient(tracking_uri=f"sqlite:///{dest}")
        client.create_run("0")
        client._tracking_client.store.engine.dispose()
    head = ScriptDirectory.from_config(_get_alembic_config("")).get_current_head()
    older = ScriptDirectory.from_config(_get_alembic_config("")).get_revision(head).down_revision
    con = sqlite3.connect(dest)
    con.execute("UPDATE alembic_version SET version_num = ?", (older,))
    con.commit()
    con.close()
    return dest


@pytest.mark.parametrize("with_run", [False, True], ids=["empty", "holding_a_run"])
def test_half_migrated_store(with_run, long_table, tmp_path, mlflow_template_db):
    """Defect 5: a store left half-migrated by an interrupt failed every later run for good."""
    db = _half_migrated(mlflow_template_db, tmp_path / "mlruns.db", with_run=with_run)
    path = _csv(long_table, tmp_path / "t.csv")
    run_dir, cache = tmp_path / "run", tmp_path / "cache"
    out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking.log_artifacts=false",
                    f"hydra.run.dir={run_dir}", "metrics.timing_repeats=1",
                    env={"REPRO_CACHE_DIR": str(cache), "MLFLOW_TRACKING_URI": f"sqlite:///{db}"})
    if with_run:
        assert_refused(out, "run", re.escape(str(db)), "holds 1 run", "mlflow db upgrade")
        assert not (run_dir / "results.json").exists()
    else:  # nothing to lose: replaced by a complete store, and the run is recorded in it
        assert out.returncode == 0, out.stderr
        from mlflow import MlflowClient

        client = MlflowClient(tracking_uri=f"sqlite:///{db}")
        runs = client.search_runs([client.get_experiment_by_name("repro").experiment_id])
        assert [r.info.status for r in runs] == ["FINISHED"]


# --------------------------------------------------------------------------- config values (defect 6)

# id -> (command, overrides, needles). Every value is refused by repro.config.validation before the
# command reads or writes anything, with one line naming the key, the value and what is allowed.
CONFIG_PROBES: dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]] = {
    "seed_negative": ("run", ("seed=-5",), ("seed=-5", "0 to 2\\*\\*32-1")),
    "seed_beyond_2_32": ("run", ("seed=4294967296",), ("seed=4294967296", "0 to 2\\*\\*32-1")),
    "max_iter_0": ("run", ("model.max_iter=0",), ("model.max_iter=0", ">= 1")),
    "reg_covar_negative": ("run", ("model.reg_covar=-1",), ("model.reg_covar=-1", ">= 0")),
    "tol_negative": ("run", ("model.tol=-1",), ("model.tol=-1", ">= 0")),
    "n_init_0": ("run", ("model.n_init=0",), ("model.n_init=0", ">= 1")),
    "random_state_negative": ("run", ("model.random_state=-1",), ("model.random_state=-1", "or null")),
    "silhouette_metric_bogus": ("run", ("metrics.silhouette_metric=bogus",),
                                ("metrics.silhouette_metric='bogus'", "euclidean", "cosine")),
    "svm_kernel_bogus": ("run", ("baseline.svm_kernel=bogus",), ("baseline.svm_kernel='bogus'", "rbf", "linear")),
    "max_frames_0": ("run", ("data.max_frames=0",), ("data.max_frames=0", ">= 1")),
    "max_frame_ratio_half": ("run", ("data.max_frame_ratio=0.5",), ("data.max_frame_ratio=0.5", ">= 1.0")),
    "test_person_fraction_1": ("run", ("data.test_person_fraction=1.0",), ("data.test_person_fraction=1.0",)),
    "table_format_xls": ("generate", ("output.table_format=xls",), ("output.table_format='xls'", "parquet")),
    # a float knob without a rule of its own: every numeric field is finite (issue 21, part 5)
    "difficulty_nan": ("run", ("data.synth.difficulty=nan",), ("data.synth.difficulty=nan", "finite")),
    "outlier_prob_nan": ("run", ("data.synth.sensor.outlier_prob=nan",), ("data.synth.sensor.outlier_prob=nan",)),
    "tremor_low_nan": ("run", ("data.synth.persons.tremor_m.low=nan",), ("data.synth.persons.tremor_m.low=nan",)),
    "camera_fx_inf": ("render", ("video.render.camera.fx=inf",), ("video.render.camera.fx=inf", "> 0")),
    "generate_outlier_prob_nan": ("generate", ("data.synth.sensor.outlier_prob=nan",), ("outlier_prob=nan",)),
    # sizes beyond the budget (repro.config.budget): refused before any work, naming the fields
    "n_frames_billion": ("run", ("data.synth.n_frames=1000000000",),
                         ("data.synth.n_frames=1000000000", "GiB", "budget.memory_gib")),
    "n_frames_200000": ("run", ("data.synth.n_frames=200000",), ("data.synth.n_frames=200000", "budget.memory_gib")),
    "train_videos_billion": ("run", ("data.synth.splits.train_videos_per_gesture=1000000000",),
                             ("train_videos_per_gesture=1000000000", "budget.memory_gib")),
    "generate_n_frames_billion": ("generate", ("data.synth.n_frames=1000000000",), ("n_frames=1000000000", "budget")),
    "timing_repeats_billion": ("run", ("metrics.timing_repeats=1000000000",),
                               ("metrics.timing_repeats=1000000000", "budget.operations")),
    "max_iter_billion": ("run", ("model.max_iter=1000000000",), ("model.max_iter=1000000000", "budget.operations")),
    # keys the schema does not have (Hydra's + adds them past the schema)
    "unknown_model_key": ("run", ("+model.foo=1",), ("model.foo", "not a config key")),
    "misspelt_model_key": ("run", ("+model.n_inti=3",), ("model.n_inti", "did you mean model.n_init")),
    "unknown_top_key": ("generate", ("+foo=1",), ("foo", "not a config key")),
    "overwrite_not_a_bool": ("run", ("+overwrite=maybe",), ("overwrite='maybe'", "true or false")),
    # values the stages refused only after the run directory was claimed
    "n_frames_0": ("run", ("data.synth.n_frames=0",), ("data.synth.n_frames", ">= 2")),
    "synth_fps_0": ("run", ("data.synth.fps=0",), ("data.synth.fps", "> 0")),
    "frame_dropout_1_5": ("run", ("data.synth.sensor.frame_dropout=1.5",), ("frame_dropout", "\\[0, 1\\]")),
    "n_seeds_0": ("run", ("eval.n_seeds=0",), ("eval.n_seeds=0", ">= 1")),
    "n_components_0": ("run", ("model.n_components=0",), ("model.n_components=0", ">= 1")),
    "eval_workers_0": ("run", ("eval.workers=0",), ("eval.workers=0", "from 1 to")),
    "replicate_seeds_beyond_2_32": ("run", ("seed=4294967295", "eval.n_seeds=2"), ("eval.n_seeds=2", "4294967295")),
    "calibration_seed": ("run", ("data=paper_calibrated", "seed=0"), ("calibrate this data preset", "seed >= ")),
    "segment_downscale_3": ("run", ("video.segment.downscale=3",), ("video.segment.downscale", "1, 2 or 4")),
    "robot_episodes_0": ("robot", ("robot.episodes=0",), ("robot.episodes=0", ">= 1")),
}


@pytest.mark.parametrize("probe", list(CONFIG_PROBES))
def test_config_probe(probe, tmp_path):
    command, overrides, needles = CONFIG_PROBES[probe]
    run_dir, cache = tmp_path / "run", tmp_path / "cache"
    tracking = ("tracking=none",) if command == "run" else ()
    out = run_repro(command, *overrides, *tracking, f"hydra.run.dir={run_dir}", env={"REPRO_CACHE_DIR": str(cache)})
    assert_refused(out, command, *needles)
    # Exactly one line on stderr, Hydra's log lines included: the value is refused before any work.
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert not run_dir.exists(), f"refused before anything is written, yet {sorted(p.name for p in run_dir.iterdir())}"
    assert not cache.exists() or not any(cache.iterdir())


def test_max_frames_reaches_the_table_reader(long_table, tmp_path):
    """data.max_frames is the reader's cap: 30 refuses the 40-frame clips, naming the value."""
    path = _csv(long_table, tmp_path / "t.csv")
    run_dir, cache = tmp_path / "run", tmp_path / "cache"
    out = run_repro("run", "data=landmarks", f"data.path={path}", "data.max_frames=30", "tracking=none",
                    f"hydra.run.dir={run_dir}", env={"REPRO_CACHE_DIR": str(cache)})
    assert_refused(out, "run", re.escape(str(path)), "column 'frame'", "max_frames=30")
    assert_no_artefacts(run_dir, cache)


COMMAND_CONFIGS = ("run", "generate", "render", "extract", "robot_cmd", "calibrate")
PRESETS = sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml"))


@pytest.mark.parametrize("config_name", COMMAND_CONFIGS)
def test_validation_accepts_the_defaults_of_every_command(config_name):
    """The schema's rules must not refuse what the project ships: every command's default config passes."""
    from conftest import compose

    from repro.app.config_check import check_composed

    check_composed(compose(config_name, as_object=False))


@pytest.mark.parametrize("preset", PRESETS)
def test_validation_accepts_every_experiment_preset(preset):
    """Every shipped preset fits the default budget (a sweep's axes: each of its values)."""
    import yaml

    from conftest import compose

    from repro.app.config_check import check_composed

    sweep = (yaml.safe_load((ROOT / "conf" / "experiment" / f"{preset}.yaml").read_text()) or {})
    params = ((sweep.get("hydra") or {}).get("sweeper") or {}).get("params") or {}
    overrides = [f"experiment={preset}"]
    for key, values in params.items():  # the largest value of every numeric axis
        options = [v.strip() for v in str(values).split(",")]
        numbers = [float(v) for v in options if v.replace(".", "", 1).isdigit()]
        if numbers and len(numbers) == len(options):
            overrides.append(f"{key}={options[numbers.index(max(numbers))]}")
    check_composed(compose("run", overrides, as_object=False))


# --------------------------------------------------------------------------- I/O errors


def test_cache_dir_occupied_by_a_file(long_table, tmp_path):
    path = _csv(long_table, tmp_path / "t.csv")
    blocker = tmp_path / "cache"
    blocker.write_text("not a directory")
    out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking=none",
                    f"hydra.run.dir={tmp_path / 'run'}", "metrics.timing_repeats=1",
                    env={"REPRO_CACHE_DIR": str(blocker)})
    assert_refused(out, "run", re.escape(str(blocker)), "a file is in the way|not a directory")
    assert not (tmp_path / "run" / "results.json").exists()


def test_run_dir_occupied_by_a_file(tmp_path):
    blocker = tmp_path / "run"
    blocker.write_text("not a directory")
    out = run_repro("run", "tracking=none", f"hydra.run.dir={blocker}", env={"REPRO_CACHE_DIR": str(tmp_path / "c")})
    assert_refused(out, "run", re.escape(str(blocker)))
    assert blocker.read_text() == "not a directory"


def test_report_out_unwritable(tmp_path, finished_run):
    blocker = tmp_path / "occupied"
    blocker.write_text("x")
    out = run_repro("report", str(finished_run), "--out", str(blocker / "report"), env={})
    assert_refused(out, "report", re.escape(str(blocker)), "write the report")


@pytest.mark.parametrize("errno_, reason", [(28, "disk full"), (30, "read-only file system"),
                                            (13, "permission denied")])
def test_an_os_error_inside_a_command_is_one_line(errno_, reason, monkeypatch, capsys):
    """Disk full (ENOSPC), a read-only file system, a permission: simulated where a run writes."""
    from repro.app import cli

    def task(cfg):
        raise OSError(errno_, os.strerror(errno_), "/some/run/dir/features.csv")

    from conftest import compose

    monkeypatch.setattr(cli, "_is_multirun", lambda: False)
    cfg = compose("run", ["tracking=none"], as_object=False)  # the guard checks it before the task
    with pytest.raises(SystemExit) as exc:
        cli._guard(task, "run")(cfg)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("repro run: error: /some/run/dir/features.csv: cannot "), err
    assert reason in err[0]


def test_unreadable_input_is_named_with_the_operation(tmp_path, monkeypatch):
    """PermissionError while hashing the input (simulated: the tests run as root, which reads anything)."""
    from repro.run import experiment
    from repro.config import DataConfig, DataSource, RunConfig
    from repro.errors import StorageError

    table = tmp_path / "t.csv"
    table.write_text("x")

    def denied(path):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(experiment, "file_sha256", denied)
    cfg = RunConfig(data=DataConfig(source=DataSource.landmarks, path=str(table)))
    with pytest.raises(StorageError, match=re.escape(str(table)) + ".*cannot read the input table.*permission denied"):
        experiment.run_key(cfg)


# --------------------------------------------------------------------------- run directories (defect 3)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory, long_table):
    """A complete run of the small table (seed 0) in a run directory of its own."""
    d = tmp_path_factory.mktemp("finished")
    path = _csv(long_table, d / "t.csv")
    run_dir = d / "run"
    out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking=none", f"hydra.run.dir={run_dir}",
                    "metrics.timing_repeats=1", "notes.enabled=false", env={"REPRO_CACHE_DIR": str(d / "cache")})
    assert out.returncode == 0, out.stderr
    return run_dir


def _rerun(run_dir: Path, table: Path, *extra: str) -> Outcome:
    return run_repro("run", "data=landmarks", f"data.path={table}", "tracking=none", f"hydra.run.dir={run_dir}",
                     "metrics.timing_repeats=1", "notes.enabled=false", *extra,
                     env={"REPRO_CACHE_DIR": str(run_dir.parent / "cache")})


def test_a_reused_run_dir_is_refused_then_moved_aside_with_overwrite(finished_run, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    table = finished_run.parent / "t.csv"
    before = (run_dir / "results.json").read_bytes()

    out = _rerun(run_dir, table, "seed=1")
    assert_refused(out, "run", re.escape(str(run_dir)), "another run", "\\+overwrite=true")
    assert (run_dir / "results.json").read_bytes() == before, "a refused run touches nothing"

    out = _rerun(run_dir, table, "seed=1", "+overwrite=true")
    assert out.returncode == 0, out.stderr
    (aside,) = run_dir.glob("earlier-run-*")
    assert (aside / "results.json").read_bytes() == before
    assert json.loads((run_dir / "results.json").read_text())["config"]["seed"] == 1
    # only the files a run writes were moved; Hydra's own stay where Hydra writes them
    assert {p.name for p in aside.iterdir()} <= {"results.json", "features.csv", "model.json", "em_trace.csv",
                                                 "claims.md", "config.yaml", "job.json", "error.txt"}


@pytest.mark.parametrize("bad", ["model.n_init=0", "+model.foo=1", "data.fps=nan"])
def test_a_refused_rerun_leaves_the_finished_run_dir_as_it_was(bad, finished_run, tmp_path):
    """Its results.json and the config record beside it (.hydra/config.yaml) stay one run's."""
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    before = {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    out = _rerun(run_dir, finished_run.parent / "t.csv", bad)
    assert_refused(out, "run", re.escape(bad.lstrip("+").split("=")[0]))
    after = {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    assert after == before


def test_a_failed_overwrite_leaves_no_results_json_that_is_not_its_own(finished_run, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    out = _rerun(run_dir, tmp_path / "missing.csv", "+overwrite=true")
    assert out.returncode == 2, out.stderr
    assert not (run_dir / "results.json").exists()
    assert json.loads((run_dir / "job.json").read_text())["status"] == "failed"
    assert list(run_dir.glob("earlier-run-*/results.json"))


@pytest.mark.parametrize("tamper", ["job_failed", "other_run_key"])
def test_report_refuses_a_run_dir_that_is_not_one_run(tamper, finished_run, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    job = json.loads((run_dir / "job.json").read_text())
    if tamper == "job_failed":
        job.update(status="failed", error="DataError: boom")
        needles = ("job.json", "failed")
    else:
        job["run_key"] = "0" * 64
        needles = ("different runs",)
    (run_dir / "job.json").write_text(json.dumps(job))
    out = run_repro("report", str(run_dir), "--out", str(tmp_path / "report"), env={})
    assert_refused(out, "report", *needles)
    assert not (tmp_path / "report" / "index.html").exists()


def test_a_bad_value_in_a_sweep_fails_its_jobs_not_the_sweep(tmp_path):
    """In a multirun the refused job is a failed job (job.json, error.txt, summary row), no traceback."""
    sweep = tmp_path / "sweep"
    # (the jobs in this process: Hydra's basic launcher; a joblib worker would import everything again)
    out = run_repro("run", "-m", "model.max_iter=0,-1", "tracking=none", "hydra/launcher=basic", f"hydra.sweep.dir={sweep}",
                    env={"REPRO_CACHE_DIR": str(tmp_path / "cache")})
    assert out.returncode == 1, out.stderr
    assert "Traceback" not in out.stderr
    rows = list(csv.DictReader((sweep / "summary.csv").open()))
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert "model.max_iter=0 is not allowed" in rows[0]["error"]
    for job in ("0", "1"):
        assert {p.name for p in (sweep / job).iterdir()} <= ERROR_RECORD
        assert json.loads((sweep / job / "job.json").read_text())["status"] == "failed"


def test_a_real_full_disk_is_one_line_naming_the_file(tmp_path):
    """ENOSPC for real: the run directory on a 256 KiB tmpfs (needs mount rights; skipped without)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = run_repro("run", "tracking=none", "data.synth.splits.people_persons=0", "metrics.timing_repeats=1",
                        "notes.enabled=false", f"hydra.run.dir={mnt / 'run'}",
                        env={"REPRO_CACHE_DIR": str(tmp_path / "cache")})
        line = assert_refused(out, "run", re.escape(str(mnt / "run")), "disk full")
        assert "cannot write" in line, line
        assert not (mnt / "run" / "results.json").exists()
    finally:
        subprocess.run(["umount", str(mnt)], check=True)
