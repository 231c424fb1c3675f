"""`repro diff` and `repro ls` on small real runs and sweeps of `repro run`."""
from __future__ import annotations

import json
import shutil

import pytest
import yaml

from conftest import SMALL, run_cli


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two single runs under <proj>/outputs/ (seed 0 and seed 1, the second named and tagged) and
    one two-job sweep under <proj>/multirun/."""
    proj = tmp_path_factory.mktemp("proj")
    a, b = proj / "outputs" / "run" / "a", proj / "outputs" / "run" / "b"
    for path, extra in ((a, ["seed=0"]), (b, ["seed=1", "name=second", "tags=[friday,abl]"])):
        proc = run_cli("run", *SMALL, "tracking=none", *extra, f"hydra.run.dir={path}", cwd=proj)
        assert proc.returncode == 0, proc.stderr[-2000:]
    sweep = proj / "multirun" / "s"
    proc = run_cli("run", "-m", *SMALL, "tracking=none", "hydra/launcher=basic", "seed=0,1", "name=swp",
                   f"hydra.sweep.dir={sweep}", cwd=proj)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return {"proj": proj, "a": a, "b": b, "sweep": sweep}


def _diff(*args, cwd=None):
    proc = run_cli("diff", *map(str, args), "--json", cwd=cwd)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_diff_runs_names_config_keys_metrics_and_verdicts(runs, tmp_path):
    a, b = runs["a"], runs["b"]
    d = _diff(a, b)
    keys = {c["key"]: (c["a"], c["b"]) for c in d["config"]}
    assert keys["seed"] == (0, 1) and keys["name"] == (None, "second")
    assert keys["tags"] == ([], ["friday", "abl"])
    assert "model.covariance_type" not in keys  # equal keys are not listed
    ra = json.loads((a / "results.json").read_text())["metrics"]
    rb = json.loads((b / "results.json").read_text())["metrics"]
    metrics = {m["metric"]: m for m in d["metrics"]}
    m = metrics["silhouette_train"]
    assert m["a"] == ra["silhouette_train"] and m["b"] == rb["silhouette_train"]
    assert m["change"] == pytest.approx(rb["silhouette_train"] - ra["silhouette_train"])
    assert m["relative"] == pytest.approx(m["change"] / abs(ra["silhouette_train"]))
    assert "recognition_time_s_per_clip" not in metrics  # wall clock: only with --all
    unchanged = [k for k in ra if k in rb and ra[k] == rb[k] and isinstance(ra[k], float)]
    assert unchanged and not set(unchanged) & set(metrics)
    # the same run against itself: nothing differs
    same = _diff(a, a)
    assert same["config"] == [] and same["metrics"] == [] and same["verdicts"] == []
    # a verdict changed in a copy is reported with both sides
    c = tmp_path / "c"
    shutil.copytree(a, c)
    results = json.loads((c / "results.json").read_text())
    claim = next(x for x in results["claims"] if x["verdict"] != "contradicted")
    old, claim["verdict"] = claim["verdict"], "contradicted"
    (c / "results.json").write_text(json.dumps(results))
    assert _diff(a, c)["verdicts"] == [{"claim": claim["id"], "a": old, "b": "contradicted"}]
    text = run_cli("diff", str(a), str(b)).stdout
    assert "seed" in text and "silhouette_train" in text and "%" in text


def test_diff_sweeps_pairs_jobs_by_overrides(runs, tmp_path):
    sweep = runs["sweep"]
    other = tmp_path / "other"
    shutil.copytree(sweep, other)
    # B's jobs in the other order: pairing must follow the overrides, not the job numbers
    (other / "0").rename(other / "tmp")
    (other / "1").rename(other / "0")
    (other / "tmp").rename(other / "1")
    d = _diff(sweep, other)
    assert d["kind"] == "sweep" and d["unpaired_a"] == [] and d["unpaired_b"] == []
    pairs = {tuple(p["overrides"]): (p["a"], p["b"]) for p in d["jobs"]}
    assert pairs[("seed=0",)] == (str(sweep / "0"), str(other / "1"))
    assert all(p["metrics"] == [] and p["config"] == [] for p in d["jobs"])
    assert d["aggregate"] == []
    # a sweep against a run is refused in one line
    proc = run_cli("diff", str(sweep), str(runs["a"]))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "two runs or two sweeps" in proc.stderr


def test_diff_sweep_aggregate_is_the_mean_over_jobs(runs, tmp_path):
    sweep = runs["sweep"]
    other = tmp_path / "other"
    shutil.copytree(sweep, other)
    results = json.loads((other / "0" / "results.json").read_text())
    results["metrics"]["silhouette_test"] += 0.1
    (other / "0" / "results.json").write_text(json.dumps(results))
    d = _diff(sweep, other)
    agg = {m["metric"]: m for m in d["aggregate"]}
    assert list(agg) == ["silhouette_test"]
    assert agg["silhouette_test"]["change"] == pytest.approx(0.05)  # 0.1 on one job of two


def test_diff_refuses_what_is_not_a_run(runs, tmp_path):
    for bad in (tmp_path, tmp_path / "missing"):
        proc = run_cli("diff", str(runs["a"]), str(bad))
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and str(bad) in lines[0] and "Traceback" not in proc.stderr
    unfinished = tmp_path / "unfinished"
    unfinished.mkdir()
    (unfinished / "job.json").write_text(json.dumps({"status": "failed"}))
    proc = run_cli("diff", str(runs["a"]), str(unfinished))
    assert proc.returncode == 2 and "did not complete" in proc.stderr


def test_ls_lists_runs_and_sweeps_with_names_tags_status(runs):
    proj = runs["proj"]
    proc = run_cli("ls", "--json", cwd=proj)  # default roots: outputs/ and multirun/ of the cwd
    assert proc.returncode == 0, proc.stderr
    rows = {r["path"]: r for r in json.loads(proc.stdout)}
    assert set(rows) == {str(runs["a"]), str(runs["b"]), str(runs["sweep"])}  # the sweep's jobs are its row
    b, s = rows[str(runs["b"])], rows[str(runs["sweep"])]
    assert b["name"] == "second" and b["tags"] == ["friday", "abl"] and b["status"] == "ok"
    assert rows[str(runs["a"])]["name"] == "a"  # unnamed: the directory's name
    metrics = json.loads((runs["b"] / "results.json").read_text())["metrics"]
    assert b["metrics"]["silhouette_train"] == metrics["silhouette_train"]
    claims = json.loads((runs["b"] / "results.json").read_text())["claims"]
    measured = [c["verdict"] for c in claims if c["class"] == "measured"]
    assert sum(b["verdicts"].values()) == len(measured)
    assert b["verdicts"] == {v: measured.count(v) for v in set(measured)}
    assert list(b["verdicts"].values()) == sorted(b["verdicts"].values(), reverse=True)
    assert s["kind"] == "sweep" and s["name"] == "swp" and s["status"].startswith("2/2 jobs")
    jobs = [json.loads((runs["sweep"] / n / "results.json").read_text())["metrics"]["silhouette_train"] for n in "01"]
    assert s["metrics"]["silhouette_train"] == pytest.approx(sum(jobs) / 2)
    text = run_cli("ls", "--root", str(proj / "outputs"), cwd=proj).stdout
    assert "second" in text and "friday,abl" in text and "swp" not in text
    verdict, n = next(iter(b["verdicts"].items()))
    assert f"{n} {verdict}" in text
    tagged = json.loads(run_cli("ls", "--json", "--tag", "friday", cwd=proj).stdout)
    assert [r["name"] for r in tagged] == ["second"]
    assert run_cli("show", "--json", cwd=proj).stdout == proc.stdout  # the alias
    bad = run_cli("ls", "--root", str(proj / "nope"))
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_name_and_tags_do_not_change_the_run_key(runs):
    """A name is a label: the same computation under two names has one run key (resume, cache)."""
    from conftest import compose
    from repro.run.experiment import run_key

    plain = compose("run", SMALL)
    named = compose("run", SMALL + ["name=x", "tags=[a]"])
    assert named.name == "x" and named.tags == ["a"]
    assert run_key(plain) == run_key(named)
    assert run_key(plain) != run_key(compose("run", SMALL + ["seed=9"]))
    hydra_cfg = yaml.safe_load((runs["b"] / ".hydra" / "config.yaml").read_text())
    assert hydra_cfg["name"] == "second"


def test_run_roots_are_hydras_directories():
    """paths.OUTPUTS_DIR / MULTIRUN_DIR (what ls searches, where reports go) are where
    conf/hydra/default.yaml puts runs and sweeps."""
    from conftest import CONF
    from repro import paths

    hydra = yaml.safe_load((CONF / "hydra" / "default.yaml").read_text())
    assert hydra["run"]["dir"].split("/")[0] == paths.OUTPUTS_DIR
    assert hydra["sweep"]["dir"].split("/")[0] == paths.MULTIRUN_DIR


@pytest.mark.slow  # a tracked run: imports mlflow, ~18 s
def test_name_and_tags_reach_the_mlflow_run(tracking_env, tmp_path):
    from mlflow import MlflowClient

    proc = run_cli("run", *SMALL, "name=my-baseline", "tags=[friday,abl]", f"hydra.run.dir={tmp_path / 'r'}",
                   env=tracking_env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run_id = json.loads((tmp_path / "r" / "job.json").read_text())["mlflow_run_id"]
    run = MlflowClient(tracking_env["MLFLOW_TRACKING_URI"]).get_run(run_id)
    assert run.info.run_name.startswith("my-baseline")
    assert run.data.tags["repro.name"] == "my-baseline" and run.data.tags["repro.tags"] == "friday,abl"



@pytest.mark.slow  # a tracked run and a tracked 2-job sweep (imports mlflow), ~60 s
def test_ls_lists_the_runs_of_an_mlflow_store(tracking_env, tmp_path):
    uri = tracking_env["MLFLOW_TRACKING_URI"]
    proj = tmp_path / "proj"
    proj.mkdir()
    run_dir, sweep_dir = proj / "outputs" / "r", proj / "multirun" / "s"
    # seed 5: not one of the sweep's (a job of the same run key would reuse this run's result and record)
    proc = run_cli("run", *SMALL, "seed=5", "name=tracked", "tags=[t1]", f"hydra.run.dir={run_dir}",
                   env=tracking_env, cwd=proj)
    assert proc.returncode == 0, proc.stderr[-2000:]
    proc = run_cli("run", "-m", *SMALL, "hydra/launcher=basic", "seed=0,1", f"hydra.sweep.dir={sweep_dir}",
                   env=tracking_env, cwd=proj)
    assert proc.returncode == 0, proc.stderr[-2000:]
    from_dirs = {r["path"]: r for r in json.loads(run_cli("ls", "--json", cwd=proj).stdout)}

    elsewhere = tmp_path / "elsewhere"  # no run directories here: every row comes from the store
    elsewhere.mkdir()
    proc = run_cli("ls", "--json", "--uri", uri, cwd=elsewhere, env=tracking_env)
    assert proc.returncode == 0, proc.stderr
    tracked = {r["path"]: r for r in json.loads(proc.stdout)}
    assert set(tracked) == {str(run_dir.resolve()), str(sweep_dir.resolve())}  # jobs are their sweep's row
    run, sweep = tracked[str(run_dir.resolve())], tracked[str(sweep_dir.resolve())]
    want_run, want_sweep = from_dirs[str(run_dir)], from_dirs[str(sweep_dir)]
    assert run["kind"] == "run" and run["name"] == "tracked" and run["tags"] == ["t1"] and run["status"] == "ok"
    assert run["verdicts"] == want_run["verdicts"] and sum(run["verdicts"].values()) > 0
    assert run["metrics"] == pytest.approx(want_run["metrics"])
    assert sweep["kind"] == "sweep" and sweep["status"] == "2 jobs, 2 ok"
    assert sweep["verdicts"] == want_sweep["verdicts"]
    assert sweep["metrics"] == pytest.approx(want_sweep["metrics"])

    merged = json.loads(run_cli("ls", "--json", "--uri", uri, cwd=proj, env=tracking_env).stdout)
    assert len(merged) == 2 and all(r["mlflow_run_id"] for r in merged)  # one row per directory
    text = run_cli("ls", "--uri", uri, cwd=proj, env=tracking_env).stdout
    assert "mlflow run" in text.splitlines()[0] and merged[0]["mlflow_run_id"][:12] in text
    missing = run_cli("ls", "--uri", f"sqlite:///{tmp_path / 'none.db'}", cwd=proj)
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1 and "none.db" in missing.stderr
    assert not (tmp_path / "none.db").exists()
