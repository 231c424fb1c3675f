"""Multiruns: parent/child MLflow runs, summary/aggregate, failures, resume after a kill."""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from repro.app.sweep_summary import aggregate_rows

from conftest import CONF, SMALL, compose, run_cli
from mlflow_server import MlflowServer

# SMALL minus the timing repeats, which do not matter here, plus quiet tracking
SWEEP_SMALL = [o for o in SMALL if not o.startswith("metrics.")] + ["metrics.timing_repeats=1"]


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _client(env):
    from mlflow import MlflowClient

    return MlflowClient(tracking_uri=env["MLFLOW_TRACKING_URI"])


def test_aggregate_mean_std_and_t_interval():
    from scipy import stats

    rows = [
        {"overrides": [f"seed={s}", "k=a"], "status": "ok", "metrics": {"m": v}}
        for s, v in enumerate([1.0, 2.0, 4.0])
    ] + [
        {"overrides": ["seed=0", "k=b"], "status": "ok", "metrics": {"m": 5.0}},
        {"overrides": ["seed=1", "k=b"], "status": "failed", "error": "x"},
    ]
    wide, long = aggregate_rows(rows)
    x = np.array([1.0, 2.0, 4.0])
    half = stats.t.ppf(0.975, 2) * x.std(ddof=1) / math.sqrt(3)
    a = wide.set_index("k").loc["a"]
    assert a["overrides"] == "k=a" and a["m_n"] == 3
    assert a["m_mean"] == pytest.approx(x.mean()) and a["m_std"] == pytest.approx(x.std(ddof=1))
    assert a["m_ci_low"] == pytest.approx(x.mean() - half) and a["m_ci_high"] == pytest.approx(x.mean() + half)
    b = wide.set_index("k").loc["b"]
    assert b["m_n"] == 1 and b["n_failed"] == 1 and b["n_jobs"] == 2 and math.isnan(b["m_std"])
    assert "seed" not in wide.columns
    la = long.set_index(["k", "metric"]).loc[("a", "m")]
    assert la["mean"] == pytest.approx(x.mean()) and la["ci_high"] == pytest.approx(x.mean() + half)


def test_parent_metrics_have_readable_names_and_tracking_overrides_are_no_columns(tmp_path):
    """The parent's per-group metrics are named by the overrides that set a group apart
    (``key:value``), one ``/<stat>`` per statistic, no ``group<i>.`` prefix and no interval of
    an interval bound (``..._ci_high_ci_high``); tracking settings are no column nor group."""
    from repro.app.sweep_summary import group_metrics, write_summary

    rows = [{"overrides": [f"seed={s}", f"model.covariance_type={c}", "features=std", "tracking.uri=http://h:5000",
                           "tracking.experiment_name=e"], "status": "ok", "job_num": i,
             "metrics": {"accuracy_test": 0.5 + s / 10, "accuracy_people_ci_high": 0.9}}
            for i, (c, s) in enumerate((c, s) for c in ("full", "diag") for s in range(3))]
    keys = write_summary(rows, tmp_path / "summary.csv")
    assert keys == ["seed", "model.covariance_type", "features"]
    assert not [c for c in _rows(tmp_path / "summary.csv")[0] if c.startswith("tracking.")]
    wide, long = aggregate_rows(rows)
    assert not [c for c in list(wide.columns) + list(long.columns) if c.startswith("tracking")]
    assert list(wide["overrides"]) == ["model.covariance_type=full features=std", "model.covariance_type=diag features=std"]
    names = group_metrics(wide)
    assert names["model.covariance_type:full/accuracy_test/mean"] == pytest.approx(0.6)
    assert names["model.covariance_type:diag/accuracy_test/n"] == 3
    assert {"model.covariance_type:diag/accuracy_test/ci_low", "model.covariance_type:full/n_jobs"} <= set(names)
    assert not [k for k in names if "ci_high/" in k or "_ci_high_ci_high" in k or k.startswith("group")]
    one = group_metrics(aggregate_rows(rows[:3])[0])  # a sweep of one group: named by its overrides
    assert "model.covariance_type:full features:std/accuracy_test/mean" in one


def test_intervals_of_bounded_metrics_stay_in_range():
    rows = [{"overrides": [f"seed={s}"], "status": "ok",
             "metrics": {"accuracy_test": v, "silhouette_train": -v, "em_lower_bound": v}}
            for s, v in enumerate([0.75, 1.0, 1.0])]
    (row,) = aggregate_rows(rows)[0].to_dict("records")
    assert row["accuracy_test_ci_low"] < 0.75 and row["accuracy_test_ci_high"] == 1.0  # t-interval would pass 1
    assert row["silhouette_train_ci_low"] == -1.0
    assert row["em_lower_bound_ci_high"] > 1.0  # unbounded metrics are not clipped


def test_replicates_follow_sweep_replicate_keys():
    """One replicate rule (repro.evaluation.stats): ``*.seed`` is a replicate by default, and any key can
    be declared one -- the same grouping as the report's."""
    rows = [{"overrides": [f"model.seed={s}", f"data.path={p}", "k=a"], "status": "ok", "metrics": {"m": s + i}}
            for i, p in enumerate(["x.csv", "y.csv"]) for s in range(2)]
    wide, _ = aggregate_rows(rows)
    assert sorted(wide["overrides"]) == ["data.path=x.csv k=a", "data.path=y.csv k=a"]
    assert "model.seed" not in wide.columns and set(wide["m_n"]) == {2}
    (row,) = aggregate_rows(rows, replicate_keys=("*.seed", "data.path"))[0].to_dict("records")
    assert row["overrides"] == "k=a" and row["m_n"] == 4 and row["m_mean"] == pytest.approx(1.0)


def test_sweep_replicate_keys_is_a_config_value():
    cfg = compose("run", ["sweep.replicate_keys=[seed,data.path]"])
    assert cfg.sweep.replicate_keys == ["seed", "data.path"]
    assert compose("run").sweep.replicate_keys == ["seed", "*.seed"]


def test_multirun_with_mlflow_survives_a_failing_job(tmp_path, tracking_env):
    """A real joblib multirun: one parent run, nested children, summary/aggregate, a failing
    job recorded FAILED while the others finish, exit status 1."""
    sweep_dir = tmp_path / "sweep"
    proc = run_cli("run", "-m", *SWEEP_SMALL, "seed=0,1", "data.synth.splits.train_videos_per_gesture=6,0",
                   f"hydra.sweep.dir={sweep_dir}", env=tracking_env, cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "2 of 4 jobs did not succeed" in proc.stderr
    rows = _rows(sweep_dir / "summary.csv")
    assert len(rows) == 4
    by_tv = {}
    for r in rows:
        by_tv.setdefault(r["data.synth.splits.train_videos_per_gesture"], []).append(r)
    assert [r["status"] for r in by_tv["6"]] == ["ok", "ok"]
    assert all(r["status"] == "failed" and "train_videos_per_gesture=0 is not allowed: expected an integer >= 1" in r["error"] for r in by_tv["0"])
    # every metric of results.json is a column
    ok_dir = Path(by_tv["6"][0]["output_dir"])
    results = json.loads((ok_dir / "results.json").read_text())
    assert float(by_tv["6"][0]["silhouette_train"]) == pytest.approx(results["metrics"]["silhouette_train"])
    # aggregate over seeds: one row per group
    agg = {r["data.synth.splits.train_videos_per_gesture"]: r for r in _rows(sweep_dir / "aggregate.csv")}
    assert set(agg) == {"6", "0"}
    values = np.array([float(r["silhouette_train"]) for r in by_tv["6"]])
    six = agg["6"]
    assert int(six["silhouette_train_n"]) == 2 and float(six["silhouette_train_mean"]) == pytest.approx(values.mean())
    assert float(six["silhouette_train_std"]) == pytest.approx(values.std(ddof=1))
    assert "seed=" not in six["overrides"] and "seed" not in six
    assert agg["0"]["n_failed"] == "2" and agg["0"]["silhouette_train_n"] == "0"
    long = [r for r in _rows(sweep_dir / "aggregate_long.csv") if r["metric"] == "silhouette_train"]
    assert [float(r["mean"]) for r in long] == [pytest.approx(values.mean())]
    # MLflow: parent + 4 nested children with honest statuses
    client = _client(tracking_env)
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id])
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    children = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert len(children) == 4
    assert sorted(c.info.status for c in children) == ["FAILED", "FAILED", "FINISHED", "FINISHED"]
    assert all("train_videos_per_gesture" in c.data.tags["repro.error"] for c in children if c.info.status == "FAILED")
    assert len({c.info.run_name for c in children}) == 4
    assert parent.info.status == "FAILED" and parent.data.metrics["n_failed"] == 2
    assert {f.path for f in client.list_artifacts(parent.info.run_id)} >= {"summary.csv", "aggregate.csv"}
    # failed jobs leave their traceback, never a results.json
    for r in by_tv["0"]:
        assert (Path(r["output_dir"]) / "error.txt").is_file()
        assert not (Path(r["output_dir"]) / "results.json").exists()


def _results_files(root: Path) -> list[Path]:
    return sorted(root.glob("multirun/*/*/results.json"))


def test_resume_after_sigkill_skips_finished_jobs(tmp_path, tracking_env):
    """Kill a running sweep (SIGKILL to its whole process group), rerun the same command:
    finished jobs are reused, the rest run, nothing is corrupt, no run stays RUNNING."""
    exe = Path(sys.executable).with_name("repro")
    # 8 jobs; with n_jobs=2 some are finished and some not yet started when we kill
    command = [str(exe), "run", "-m", *SWEEP_SMALL, "seed=range(8)"]
    env = {**os.environ, **tracking_env}
    proc = subprocess.Popen(command, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    deadline = time.time() + 240

    def reported_ok() -> list[Path]:
        return [j for j in tmp_path.glob("multirun/*/*/job.json") if '"status": "ok"' in j.read_text()]

    while len(reported_ok()) < 2:
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.time() < deadline, "sweep made no progress"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    [first_dir] = list((tmp_path / "multirun").iterdir())
    ok_before = {j.parent.name for j in reported_ok()}
    done_before = {p.parent.name: p.stat().st_mtime_ns for p in _results_files(tmp_path)}
    assert 2 <= len(ok_before) <= len(done_before) < 8, (ok_before, done_before)
    for p in _results_files(tmp_path):
        json.loads(p.read_text())  # atomic writes: a results.json is complete or absent

    rerun = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr[-3000:]
    assert list((tmp_path / "multirun").iterdir()) == [first_dir]  # resumed in place
    rows = _rows(first_dir / "summary.csv")
    assert len(rows) == 8
    status = {r["seed"]: r["status"] for r in rows}

    def seeds(jobs):
        return {json.loads((first_dir / job / "job.json").read_text())["overrides"][-1].split("=")[1] for job in jobs}

    skipped = {s for s, st in status.items() if st == "skipped"}
    # Jobs that reported completion are reused. A job killed after writing results.json but
    # before reporting may be reused too (it registers its result first); nothing else is.
    assert seeds(ok_before) <= skipped <= seeds(done_before)
    assert {s for s, st in status.items() if st == "ok"} == set(map(str, range(8))) - skipped
    for r in rows:
        if r["status"] == "skipped":
            assert r["reused_from"] == r["output_dir"]
    # finished jobs were not redone: their files are untouched
    for job, mtime in done_before.items():
        if (first_dir / job / "job.json").read_text().count('"skipped"'):
            assert (first_dir / job / "results.json").stat().st_mtime_ns == mtime
    assert not list(first_dir.glob("*/.*.tmp-*")) and not list(first_dir.glob(".*.tmp-*"))
    for r in rows:
        res = json.loads((Path(r["output_dir"]) / "results.json").read_text())
        assert res["run_key"] == json.loads((Path(r["output_dir"]) / "job.json").read_text())["run_key"]
    # MLflow: one parent (the killed one, resumed and now FINISHED), one active child per job
    client = _client(tracking_env)
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    assert not [r for r in runs if r.info.status == "RUNNING"]
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    assert parent.info.status == "FINISHED"
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    finished = [k for k in kids if k.info.status == "FINISHED"]
    assert len(finished) == 8, [(k.info.status, k.data.tags.get("repro.job_num")) for k in kids]
    assert sorted(k.data.tags["repro.job_num"] for k in finished) == sorted(map(str, range(8)))
    job_runs = {json.loads((first_dir / str(n) / "job.json").read_text())["mlflow_run_id"] for n in range(8)}
    assert job_runs == {k.info.run_id for k in finished}


def test_experiment_configs_compose_and_sweep_enough_seeds():
    """Every ablation composes job by job (typos in values fail here, not mid-sweep) and runs
    over at least 5 seeds (a `repro robot` ablation: at least 5 seeded episodes per job);
    paper_tables is one run of 20 replicate seeds; a single-run preset has folds or seeds of its own."""
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from omegaconf import OmegaConf

    from repro.config import register

    register()
    names = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
    assert {"ablation_covariance", "ablation_k", "ablation_feature", "ablation_normalisation",
            "ablation_difficulty", "ablation_frames", "ablation_voting", "ablation_granularity", "ablation_z",
            "ablation_train_size", "ablation_baselines", "ablation_robot_noise", "paper_tables"} <= set(names)
    parser = OverridesParser.create()
    for name in names:
        GlobalHydra.instance().clear()
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = hydra_compose("run", overrides=[f"experiment={name}"], return_hydra_config=True)
            node = OmegaConf.select(cfg, "hydra.sweeper.params")
            params = OmegaConf.to_container(node) if node is not None else {}
            if name == "paper_tables":
                assert not params
                assert not cfg.data.calibrated_claims  # the generator's defaults: no preset tuned to the paper
                assert cfg.eval.n_seeds >= 20  # a set of replicate seeds, not one
                continue
            if not params:  # a single-run preset (real_fingerspelling: leave-one-language-out folds)
                single = OmegaConf.to_object(hydra_compose("run", overrides=[f"experiment={name}"]))
                assert single.eval.mode.value == "lopo" or single.eval.n_seeds >= 5, name
                continue
            sweep = [f"{k}={v}" for k, v in params.items()]
            [jobs] = BasicSweeper.split_arguments(parser.parse_overrides(sweep), None)
            # A `repro robot` experiment sweeps robot.* only; its replicates are the seeded
            # episodes of every job (robot.episodes, seeds seed .. seed + episodes - 1), not a seed axis.
            primary = "robot_cmd" if all(k.startswith("robot.") for k in params) else "run"
            if primary == "robot_cmd":
                robot_cfg = OmegaConf.to_object(hydra_compose("robot_cmd", overrides=[f"experiment={name}"]))
                assert robot_cfg.robot.episodes >= 5, (name, robot_cfg.robot.episodes)
                assert len(jobs) >= 2, (name, jobs)  # an ablation: at least two levels
            else:
                seeds = {o for job in jobs for o in job if o.startswith("seed=")}
                assert len(seeds) >= 5, (name, seeds)
            # every swept value once (composing the whole product would only repeat them)
            values = {o for job in jobs for o in job if not o.startswith("seed=")}
            for value in sorted(values):
                job_cfg = hydra_compose(primary, overrides=[f"experiment={name}", value])
                OmegaConf.to_object(job_cfg)  # schema check of the value
    GlobalHydra.instance().clear()


def test_output_dirs_never_collide(tmp_path):
    """Runs started in the same instant get different directories (microseconds + pid)."""
    exe = Path(sys.executable).with_name("repro")
    procs = [
        subprocess.Popen([str(exe), "run", *SWEEP_SMALL, "tracking=none", "cache.enabled=false"], cwd=tmp_path,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for _ in range(3)
    ]
    for p in procs:
        _, err = p.communicate(timeout=300)
        assert p.returncode == 0, err[-2000:]
    dirs = list((tmp_path / "outputs" / "run").glob("*/*"))
    assert len(dirs) == 3
    assert all((d / "results.json").is_file() for d in dirs)


@pytest.mark.slow
def test_submitit_local_launcher(tmp_path, tracking_env):
    """The same sweep through submitit's local executor (the SLURM code path without SLURM)."""
    sweep_dir = tmp_path / "sweep"
    proc = run_cli("run", "-m", *SWEEP_SMALL, "seed=0,1", "hydra/launcher=submitit_local",
                   "hydra.launcher.timeout_min=10", f"hydra.sweep.dir={sweep_dir}", env=tracking_env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = _rows(sweep_dir / "summary.csv")
    assert [r["status"] for r in rows] == ["ok", "ok"]
    client = _client(tracking_env)
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id])
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    assert parent.data.tags["repro.launcher"] == "LocalLauncher"
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert len(kids) == 2 and all(k.info.status == "FINISHED" for k in kids)


@pytest.mark.slow
def test_ablation_covariance_end_to_end(tmp_path, tracking_env):
    """The issue's acceptance command on the default data: 4 covariance types x 5 seeds."""
    sweep_dir = tmp_path / "sweep"
    proc = run_cli("run", "-m", "experiment=ablation_covariance", f"hydra.sweep.dir={sweep_dir}",
                   env=tracking_env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = _rows(sweep_dir / "summary.csv")
    assert len(rows) == 20 and all(r["status"] == "ok" for r in rows)
    agg = _rows(sweep_dir / "aggregate.csv")
    assert sorted(r["model.covariance_type"] for r in agg) == ["diag", "full", "spherical", "tied"]
    assert all(r["accuracy_test_n"] == "5" for r in agg)
    client = _client(tracking_env)
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id], max_results=100)
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert len(kids) == 20 and parent.info.status == "FINISHED"


@pytest.mark.slow
def test_ctrl_c_of_a_sweep_writes_a_partial_summary_and_kills_the_parent(tmp_path, tracking_env):
    """SIGINT to the sweep's process group (what Ctrl-C does): exit 130, summary.csv says
    which jobs finished, were killed or never started, and the parent run is KILLED."""
    exe = Path(sys.executable).with_name("repro")
    sweep_dir = tmp_path / "sweep"
    proc = subprocess.Popen([str(exe), "run", "-m", *SWEEP_SMALL, "seed=range(10)", f"hydra.sweep.dir={sweep_dir}"],
                            cwd=tmp_path, env={**os.environ, **tracking_env}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 240
    while not [j for j in sweep_dir.glob("*/job.json") if '"status": "ok"' in j.read_text()]:
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.time() < deadline
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-3000:]
    rows = _rows(sweep_dir / "summary.csv")
    assert len(rows) == 10
    statuses = [r["status"] for r in rows]
    assert "ok" in statuses and "not started" in statuses
    assert set(statuses) <= {"ok", "killed", "incomplete", "not started"}
    client = _client(tracking_env)
    runs = client.search_runs([client.get_experiment_by_name("repro").experiment_id])
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    assert parent.info.status == "KILLED"


def test_rerunning_a_sweep_resumes_in_place_and_counts_each_job_once(tmp_path, tracking_env):
    """The same command twice: one sweep directory, one parent run, one child per job; the
    docs' search_runs/groupby recipe and `repro report` count each job once; the second run
    finds the sweep complete and launches nothing, leaving every record as it was; once a
    job's file changed, a third run no longer trusts it and redoes that job alone."""
    import mlflow

    command = ["run", "-m", *SWEEP_SMALL, "seed=0,1", "model.covariance_type=full,diag"]
    first = run_cli(*command, cwd=tmp_path, env=tracking_env)
    assert first.returncode == 0, first.stderr[-3000:]
    [sweep_dir] = list((tmp_path / "multirun").iterdir())
    assert sweep_dir.name.startswith("sweep-")
    results_mtime = {p: p.stat().st_mtime_ns for p in sweep_dir.glob("*/results.json")}
    records = {p: p.read_bytes() for p in sweep_dir.glob("*/job.json")}
    assert len(results_mtime) == 4 and len(records) == 4
    summary = (sweep_dir / "summary.csv").read_bytes()
    second = run_cli(*command, cwd=tmp_path, env=tracking_env)
    assert second.returncode == 0, second.stderr[-3000:]
    assert list((tmp_path / "multirun").iterdir()) == [sweep_dir]
    assert "nothing changed since" in second.stdout + second.stderr
    assert {p: p.stat().st_mtime_ns for p in sweep_dir.glob("*/results.json")} == results_mtime
    assert {p: p.read_bytes() for p in sweep_dir.glob("*/job.json")} == records
    assert (sweep_dir / "summary.csv").read_bytes() == summary
    rows = _rows(sweep_dir / "summary.csv")
    assert [r["status"] for r in rows] == ["ok"] * 4

    uri = tracking_env["MLFLOW_TRACKING_URI"]
    client = _client(tracking_env)
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    assert parent.info.status == "FINISHED"
    assert parent.data.params["model.covariance_type"] == "full,diag" and parent.data.params["seed"] == "0,1"
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert len(kids) == 4 and len(runs) == 5
    # per-group mean and interval on the parent, equal to aggregate.csv's
    aggregate = _rows(sweep_dir / "aggregate.csv")
    full = next(a for a in aggregate if a["model.covariance_type"] == "full")
    key = "model.covariance_type:full/silhouette_train/mean"
    assert parent.data.metrics[key] == pytest.approx(float(full["silhouette_train_mean"]))
    assert parent.data.metrics[key.replace("/mean", "/ci_low")] == pytest.approx(float(full["silhouette_train_ci_low"]))
    # the docs' recipe (docs/tracking.md) counts 2 seeds per group
    mlflow.set_tracking_uri(uri)
    df = mlflow.search_runs(experiment_names=["repro"])
    df = df[df["tags.mlflow.parentRunId"] == parent.info.run_id]
    counts = df.groupby("params.model.covariance_type")["metrics.accuracy_test"].count().to_dict()
    assert counts == {"diag": 2, "full": 2}
    # child params: only the groups a job uses, claims as digests
    params = kids[0].data.params
    assert not [k for k in params if k.startswith(("robot.", "video."))]
    assert "paper.claims_sha256" in params and not [k for k in params if k.startswith("paper.claims.")]
    # and the report: 4 jobs, 2 groups, the parent run id shown
    report = run_cli("report", str(sweep_dir), "--out", str(tmp_path / "report"), cwd=tmp_path, env=tracking_env)
    assert report.returncode == 0, report.stderr[-3000:]
    md = (tmp_path / "report" / "report.md").read_text()
    assert "4 job(s), 4 completed, in 2 group(s)" in md
    assert parent.info.run_id in md
    # a result file changed behind the sweep's back: not complete any more; only that job reruns
    features = sweep_dir / "0" / "features.csv"
    features.write_text(features.read_text() + "\n")
    third = run_cli(*command, cwd=tmp_path, env=tracking_env)
    assert third.returncode == 0, third.stderr[-3000:]
    assert "nothing changed since" not in third.stdout + third.stderr
    assert [r["status"] for r in _rows(sweep_dir / "summary.csv")] == ["ok", "skipped", "skipped", "skipped"]
    live = client.search_runs([exp.experiment_id], max_results=1000)
    assert len(live) == 5 and len([r for r in live if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]) == 4


def test_a_tracked_local_sweep_logs_its_jobs_from_its_own_process_under_one_complete_parent(tmp_path, tracking_env):
    """A tracked joblib sweep: the sweep's process logs each finished job directory (the workers
    never import mlflow), nested under the parent it opened at its start, before summary.csv is
    written (which names every run); the parent has the sweep's params, the counts and per-group
    metrics under readable names, the tables as artefacts, and ends FINISHED."""
    sweep_dir = tmp_path / "sweep"
    proc = run_cli("run", "-m", *SWEEP_SMALL, "seed=0,1", "model.covariance_type=full,diag",
                   f"hydra.sweep.dir={sweep_dir}", env=tracking_env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    jobs = [json.loads(p.read_text()) for p in sorted(sweep_dir.glob("*/job.json"))]
    sweep = json.loads((sweep_dir / "sweep.json").read_text())
    assert sweep["tracking"]["status"] == "logged" and sweep["outcome"]["n_ok"] == 4
    assert len(jobs) == 4 and {j["tracking"]["status"] for j in jobs} == {"logged"}
    assert {j["tracking"]["parent_run_id"] for j in jobs} == {sweep["parent_run_id"]}
    assert len({j["pid"] for j in jobs}) >= 1 and all(j["tracking_overhead_s"] > 0 for j in jobs)
    client = _client(tracking_env)
    parent = client.get_run(sweep["parent_run_id"])
    assert parent.info.status == "FINISHED" and parent.data.tags["repro.role"] == "sweep"
    assert parent.data.params["seed"] == "0,1" and parent.data.params["model.covariance_type"] == "full,diag"
    assert parent.data.metrics["n_ok"] == 4 and parent.data.metrics["n_failed"] == 0
    assert sweep["jobs_logged_by"] == "sweep"
    assert [r["mlflow_run_id"] for r in _rows(sweep_dir / "summary.csv")] == [j["mlflow_run_id"] for j in jobs]
    names = set(parent.data.metrics)
    assert {f"model.covariance_type:{c}/{m}" for c in ("full", "diag")
            for m in ("accuracy_test/mean", "accuracy_test/ci_low", "n_jobs")} <= names, sorted(names)[:20]
    assert not [k for k in names if "_ci_high/" in k or "_ci_low/" in k or k.startswith("group")], sorted(names)[:20]
    assert {f.path for f in client.list_artifacts(parent.info.run_id)} == {"summary.csv", "aggregate.csv",
                                                                            "aggregate_long.csv"}
    assert parent.data.tags["repro.sweep_dir"] == str(sweep_dir)
    kids = client.search_runs([sweep["experiment_id"]], filter_string=f"tags.`mlflow.parentRunId` = '{parent.info.run_id}'")
    assert sorted(k.info.run_id for k in kids) == sorted(j["mlflow_run_id"] for j in jobs)
    assert all(k.info.status == "FINISHED" and k.data.metrics for k in kids)


def test_a_sweep_without_its_server_ends_ok_and_repro_log_creates_parent_and_children(tmp_path, mlflow_template_db):
    """No MLflow server at the URI: the parent cannot be opened (one logged error, no
    traceback), every job still ends ok (their runs pending), exit 0. Once a server listens
    there, `repro log SWEEP_DIR` creates the parent and nests the 2 jobs' runs under it; run
    again it adds nothing."""
    import shutil

    db = tmp_path / "server.db"
    shutil.copyfile(mlflow_template_db, db)
    server = MlflowServer(db, tmp_path / "artifacts")
    sweep_dir = tmp_path / "sweep"
    env = {"REPRO_CACHE_DIR": str(tmp_path / "cache")}
    proc = run_cli("run", "-m", *SWEEP_SMALL, "seed=0,1", "hydra/launcher=basic", f"hydra.sweep.dir={sweep_dir}",
                   f"tracking.uri={server.uri}", "tracking.retry_budget_s=1", env=env, cwd=tmp_path)
    said = proc.stdout + proc.stderr
    assert proc.returncode == 0, said[-3000:]
    assert "could not open the parent MLflow run" in said and "Traceback" not in said
    sweep = json.loads((sweep_dir / "sweep.json").read_text())
    assert sweep.get("parent_run_id") is None and sweep["tracking"]["status"] == "pending"
    assert [r["status"] for r in _rows(sweep_dir / "summary.csv")] == ["ok", "ok"]
    jobs = [json.loads(p.read_text()) for p in sorted(sweep_dir.glob("*/job.json"))]
    assert [(j["status"], j["tracking"]["status"]) for j in jobs] == [("ok", "pending")] * 2
    try:
        server.start()
        for _ in range(2):
            logged = run_cli("log", str(sweep_dir), env=env, cwd=tmp_path)
            assert logged.returncode == 0, logged.stderr[-3000:]
            _one_parent_with_children(server.client(), 2, status="FINISHED")
    finally:
        server.stop()


def _one_parent_with_children(client, n: int, *, status: str) -> None:
    exp = client.get_experiment_by_name("repro")
    runs = client.search_runs([exp.experiment_id], max_results=1000)
    [parent] = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
    kids = [r for r in runs if r.data.tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert parent.info.status == status and parent.data.metrics["n_ok"] == n
    assert len(runs) == n + 1 and len(kids) == n, [(r.info.status, r.data.tags.get("repro.job_num")) for r in runs]
    assert all(k.info.status == "FINISHED" and "silhouette_train" in k.data.metrics for k in kids)
    assert sorted(k.data.tags["repro.job_num"] for k in kids) == sorted(map(str, range(n)))


@pytest.mark.slow
def test_a_sweep_whose_server_dies_midway_ends_ok_and_repro_log_completes_it(tmp_path, mlflow_template_db):
    """The server is killed while a joblib sweep runs: every job still ends ok (exit 0), those
    that could not log are pending, the parent is not left without its end once the server is
    back: `repro log SWEEP_DIR` leaves one parent, FINISHED, with its N children and metrics."""
    import shutil

    db = tmp_path / "server.db"
    shutil.copyfile(mlflow_template_db, db)
    server = MlflowServer(db, tmp_path / "artifacts").start()
    sweep_dir = tmp_path / "sweep"
    n = 6
    proc = subprocess.Popen([str(Path(sys.executable).with_name("repro")), "run", "-m", *SWEEP_SMALL,
                             f"seed=range({n})", f"hydra.sweep.dir={sweep_dir}", f"tracking.uri={server.uri}",
                             "tracking.retry_budget_s=2"],
                            cwd=tmp_path, env={**os.environ, "REPRO_CACHE_DIR": str(tmp_path / "cache")},
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.time() + 300
        while not [j for j in sweep_dir.glob("*/job.json") if '"status": "logged"' in j.read_text()]:
            assert proc.poll() is None, proc.stdout.read()[-3000:]
            assert time.time() < deadline, "no job logged"
            time.sleep(0.05)
        server.kill()  # an outage in the middle of the sweep
        said, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, said[-3000:]
        assert "Traceback" not in said
        jobs = [json.loads(p.read_text()) for p in sorted(sweep_dir.glob("*/job.json"))]
        assert [j["status"] for j in jobs] == ["ok"] * n
        assert "pending" in {j["tracking"]["status"] for j in jobs}
        assert json.loads((sweep_dir / "sweep.json").read_text())["tracking"]["status"] == "pending"
        server.start()
        logged = run_cli("log", str(sweep_dir), cwd=tmp_path)
        assert logged.returncode == 0, logged.stderr[-3000:]
        _one_parent_with_children(server.client(), n, status="FINISHED")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        server.stop()


def test_two_sweeps_in_one_process_each_get_their_own_parent(tmp_path, tracking_env):
    """A process that runs two sweeps (basic launcher: the jobs in this process) must not mix
    them: every job of both is FINISHED under its own sweep's parent."""
    code = f"""
import json, sys
from repro.app.cli import main
for name in ("a", "b"):
    assert main(["run", "-m", *{SWEEP_SMALL!r}, "seed=0,1", "hydra/launcher=basic", "sweep.resume=false",
                 "hydra.sweep.dir={tmp_path}/" + name]) == 0
"""
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env={**os.environ, **tracking_env},
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    client = _client(tracking_env)
    parents = set()
    for name in ("a", "b"):
        jobs = [json.loads(p.read_text()) for p in sorted((tmp_path / name).glob("*/job.json"))]
        assert [j["status"] for j in jobs] == ["ok", "ok"]
        parent = json.loads((tmp_path / name / "sweep.json").read_text())["parent_run_id"]
        parents.add(parent)
        assert client.get_run(parent).info.status == "FINISHED"
        assert all(client.get_run(j["mlflow_run_id"]).data.tags["mlflow.parentRunId"] == parent for j in jobs)
    assert len(parents) == 2


def _sweep_master(overrides: list[str]):
    """The composed config of `repro run -m OVERRIDES` as the sweep process holds it (with its
    hydra node), and Hydra's config loader; GlobalHydra is left initialised for the caller."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    initialize_config_dir(config_dir=str(CONF), version_base="1.3")
    loader = GlobalHydra.instance().config_loader()
    return loader.load_configuration("run", overrides, run_mode=RunMode.MULTIRUN), loader


@pytest.mark.slow  # 8 full compositions to compare against: ~20 s under load
def test_cheap_job_keys_equal_the_keys_of_a_full_composition():
    """A sweep over config groups (data=, features=) and values (a nested enum, the seed, a
    list): the run key JobConfigs derives for each job is the one the job computes from its
    own full composition (Hydra's load_sweep_config), with one composition per distinct set of
    group choices, not per job."""
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from repro.app.sweep_compose import JobConfigs, _task_config, expand_sweep
    from repro.config import as_plain
    from repro.run.experiment import run_key

    command = [*SWEEP_SMALL, "tracking=none", "data=synthetic,realistic", "features=std",
               "model.covariance_type=full,diag", "seed=0,7", "data.gestures=[wave,pick,push]"]
    master, loader = _sweep_master(command)
    try:
        jobs = expand_sweep(list(master.hydra.overrides.task))
        assert len(jobs) == 8
        configs = JobConfigs(master, loader)
        keys = []
        for job in jobs:
            full = OmegaConf.to_object(_task_config(loader.load_sweep_config(master, job)))
            cheap = configs.settings(job)
            assert as_plain(cheap) == as_plain(full), job
            assert configs.run_key(job) == run_key(full), job
            keys.append(run_key(full))
            assert cheap.data.gestures == ["wave", "pick", "push"]
        assert len(set(keys)) == 8  # every job its own result: the comparison is not vacuous
        assert configs.compositions == 2  # one per data preset
        # an override it cannot apply over a composition is composed in full: same answer
        extra = jobs[0] + ["model={covariance_type:tied}"]
        assert configs.settings(extra).model.covariance_type.value == "tied"
        assert as_plain(configs.settings(extra)) == as_plain(
            OmegaConf.to_object(_task_config(loader.load_sweep_config(master, extra))))
        assert configs.compositions == 4
    finally:
        GlobalHydra.instance().clear()


@pytest.mark.slow  # composes several configs: 10-45 s under load
def test_the_sweeper_checks_each_batch_with_one_composition_per_group_choice(tmp_path):
    """ComposeOnceSweeper launches the basic sweeper's jobs, in its batches and job numbers, after
    checking every job of a batch -- composing once per data preset, not once per job -- and a
    job that cannot compose stops the sweep before its batch is launched, as Hydra's does."""
    from types import SimpleNamespace

    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import ConfigCompositionException

    from repro.app.sweep_compose import ComposeOnceSweeper, expand_sweep

    class Counting:
        def __init__(self, loader):
            self.loader, self.composed = loader, 0

        def load_sweep_config(self, master, overrides):
            self.composed += 1
            return self.loader.load_sweep_config(master, overrides)

        def __getattr__(self, name):
            return getattr(self.loader, name)

    class Launcher:
        def __init__(self):
            self.calls = []

        def launch(self, batch, initial_job_idx):
            self.calls.append((initial_job_idx, [list(job) for job in batch]))
            return [SimpleNamespace(return_value=None) for _ in batch]

    def sweeper_for(command, max_batch_size):
        master, loader = _sweep_master([*command, f"hydra.sweep.dir={tmp_path / 'sweep'}"])
        sweeper = ComposeOnceSweeper(max_batch_size=max_batch_size)
        sweeper.hydra_context = SimpleNamespace(config_loader=Counting(loader))
        sweeper.config, sweeper.launcher = master, Launcher()
        return sweeper, list(master.hydra.overrides.task)

    try:
        sweeper, args = sweeper_for([*SWEEP_SMALL, "tracking=none", "data=synthetic,realistic", "seed=0,1,2,3"], 3)
        sweeper.sweep(args)
        jobs = expand_sweep(args)
        assert len(jobs) == 8
        assert sweeper.launcher.calls == [(0, jobs[0:3]), (3, jobs[3:6]), (6, jobs[6:8])]
        assert sweeper.hydra_context.config_loader.composed == 2
        assert (tmp_path / "sweep" / "multirun.yaml").is_file()

        sweeper, args = sweeper_for([*SWEEP_SMALL, "tracking=none", "model.covariance_type=full,bogus", "seed=0,1"], 2)
        with pytest.raises(ConfigCompositionException, match="bogus"):
            sweeper.sweep(args)
        assert [idx for idx, _ in sweeper.launcher.calls] == [0]  # the batch holding the bad job never launched
    finally:
        GlobalHydra.instance().clear()


@pytest.mark.slow  # composes several configs: 10-45 s under load
def test_finished_jobs_finds_the_registered_results_by_the_jobs_own_run_key(tmp_path):
    """finished_jobs (the SLURM launcher's question before submitting): a job is finished when its
    own run key (a full composition's) has a registered result in the cache its config names,
    and never with sweep.resume=false."""
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from repro.app.sweep_compose import _task_config, expand_sweep
    from repro.app.sweep_resume import finished_jobs
    from repro.store.cache import CacheEntry, StageCache
    from repro.run.experiment import run_key

    cache = tmp_path / "cache"
    try:
        for resume in ("true", "false"):
            master, loader = _sweep_master([*SWEEP_SMALL, "tracking=none", f"cache.dir={cache}",
                                            f"sweep.resume={resume}", "data=synthetic,realistic", "seed=0,1"])
            jobs = expand_sweep(list(master.hydra.overrides.task))
            if resume == "true":
                settings = OmegaConf.to_object(_task_config(loader.load_sweep_config(master, jobs[2])))
                StageCache(str(cache), enabled=True).store("run", run_key(settings), CacheEntry(data={"run_dir": "x"}))
                assert finished_jobs(master, jobs, config_loader=loader) == [False, False, True, False]
            else:
                assert finished_jobs(master, jobs, config_loader=loader) == [False] * 4
    finally:
        GlobalHydra.instance().clear()


def _docs_recipe() -> str:
    """The Python block of docs/tracking.md that counts a sweep's jobs (the one naming the parent)."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "tracking.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```python\n")[1:]]
    [recipe] = [b for b in blocks if "mlflow.parentRunId" in b]
    return recipe


@pytest.mark.slow
def test_the_docs_recipe_counts_each_sweeps_jobs_on_a_real_server(tmp_path, mlflow_template_db):
    """docs/tracking.md's search_runs/groupby recipe, run as written against a real `mlflow
    server` holding two sweeps of one experiment: each sweep's own counts (filtering by
    experiment alone would mix them)."""
    import shutil

    import mlflow

    db = tmp_path / "server.db"
    shutil.copyfile(mlflow_template_db, db)
    server = MlflowServer(db, tmp_path / "artifacts")
    env = {"REPRO_CACHE_DIR": str(tmp_path / "cache")}
    recipe = _docs_recipe()
    placeholder = "multirun/ablation_covariance-e8cebe492b49/sweep.json"
    assert placeholder in recipe
    try:
        server.start()
        dirs = {}
        for name, seeds in (("a", "0,1"), ("b", "2")):
            dirs[name] = tmp_path / name
            proc = run_cli("run", "-m", *SWEEP_SMALL, f"seed={seeds}", "model.covariance_type=full,diag",
                           f"hydra.sweep.dir={dirs[name]}", f"tracking.uri={server.uri}", env=env, cwd=tmp_path)
            assert proc.returncode == 0, proc.stderr[-3000:]
        counts = {}
        for name, sweep_dir in dirs.items():
            scope: dict = {}
            exec(recipe.replace(placeholder, str(sweep_dir / "sweep.json")), scope)
            counts[name] = scope["table"]["count"].to_dict()
        assert counts == {"a": {"diag": 2, "full": 2}, "b": {"diag": 1, "full": 1}}
        # both sweeps in one experiment: the experiment alone would have counted 3 per group
        mlflow.set_tracking_uri(server.uri)
        everything = mlflow.search_runs(experiment_names=["repro"])
        everything = everything[everything["tags.repro.role"] != "sweep"]
        assert everything.groupby("params.model.covariance_type").size().to_dict() == {"diag": 3, "full": 3}
    finally:
        server.stop()
