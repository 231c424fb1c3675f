"""MLflow tracking of `repro run`: what is logged, honest status, a real `mlflow server`."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from repro.app.jobs import run_job
from repro.app.run_record import flatten, run_label

from conftest import SMALL, compose, run_cli


def _client(env):
    from mlflow import MlflowClient

    return MlflowClient(tracking_uri=env["MLFLOW_TRACKING_URI"])


def _runs(env, experiment="repro"):
    c = _client(env)
    exp = c.get_experiment_by_name(experiment)
    return [] if exp is None else c.search_runs([exp.experiment_id], max_results=1000)


def test_flatten_and_label():
    flat = flatten({"a": {"b": 1, "c": [1, 2]}, "d": None, "paper": {"claims": [{"id": "x"}]},
                    "e": [{"f": 1}]})
    assert flat["a.b"] == "1" and flat["a.c"] == "[1, 2]" and flat["d"] == "null"
    assert flat["e.0.f"] == "1"
    assert "paper.claims_sha256" in flat and flat["paper.claims_n"] == "1"
    assert run_label(["seed=3", "hydra.run.dir=/x", "tracking.uri=y", "model.covariance_type=diag"],
                     "ablation_covariance") == "ablation_covariance seed=3 model.covariance_type=diag"
    assert run_label([]) == "run"


def test_run_is_logged_completely(tmp_path, tracking_env):
    settings = compose("run", SMALL + ["seed=3"])
    out = tmp_path / "run"
    res = run_job(settings, out, overrides=["seed=3"])
    assert res["status"] == "ok"
    results = json.loads((out / "results.json").read_text())
    client = _client(tracking_env)
    run = client.get_run(res["mlflow_run_id"])
    assert run.info.status == "FINISHED"
    p, m, t = run.data.params, run.data.metrics, run.data.tags
    # params: the flattened resolved config
    assert p["seed"] == "3" and p["model.covariance_type"] == "full" and p["data.synth.n_frames"] == "60"
    assert p["tracking.enabled"] == "True"
    # metrics: every scalar of results.json
    scalars = {k: v for k, v in results["metrics"].items() if isinstance(v, (int, float)) and v is not None}
    assert set(scalars) <= set(m)
    for k, v in scalars.items():
        assert m[k] == pytest.approx(float(v), rel=1e-12), k
    assert "time_model_s" in m
    # tags: git, dataset, seed, overrides, versions, claims
    assert t["repro.dataset_sha256"] == results["dataset_sha256"]
    assert t["repro.seed"] == "3" and t["repro.overrides"] == "seed=3"
    assert t["repro.run_key"] == results["run_key"]
    assert len(t["mlflow.source.git.commit"]) in (40, 7) or t["mlflow.source.git.commit"] == "unknown"
    assert t["repro.git_dirty"] in ("true", "false", "unknown")
    assert t["version.mlflow"] and t["version.numpy"] and t["version.repro"]
    assert t["claim.table3_silhouette_proposed"].endswith("(out-of-sample)")
    # artefacts: the run directory
    names = {f.path for f in client.list_artifacts(run.info.run_id)}
    assert {"config.yaml", "results.json", "features.csv", "claims.md", "model.json", "em_trace.csv"} <= names
    assert "job.json" not in names  # rewritten after the run ends; a copy would be stale
    # the local job record
    job = json.loads((out / "job.json").read_text())
    assert job["status"] == "ok" and job["mlflow_run_id"] == run.info.run_id and job["tracking_overhead_s"] > 0


def test_run_names_are_unique_and_readable(tmp_path, tracking_env):
    settings = compose("run", SMALL)
    ids = [run_job(settings, tmp_path / f"r{i}", overrides=["seed=0"])["mlflow_run_id"] for i in range(2)]
    names = [_client(tracking_env).get_run(i).info.run_name for i in ids]
    assert names[0] != names[1]
    assert all(n.startswith("seed=0-") for n in names)


def test_failed_run_is_failed_with_its_error(tmp_path, tracking_env):
    from repro.errors import ReproError

    settings = compose("run", SMALL + ["data.synth.splits.train_videos_per_gesture=0"])
    with pytest.raises(ReproError, match="train_videos_per_gesture"):
        run_job(settings, tmp_path / "bad", overrides=["data.synth.splits.train_videos_per_gesture=0"])
    [run] = _runs(tracking_env)
    assert run.info.status == "FAILED"
    assert "train_videos_per_gesture must be >= 1" in run.data.tags["repro.error"]
    text = _client(tracking_env).download_artifacts(run.info.run_id, "error.txt", str(tmp_path))
    assert "ConfigError" in Path(text).read_text()
    assert not (tmp_path / "bad" / "results.json").exists()
    job = json.loads((tmp_path / "bad" / "job.json").read_text())
    assert job["status"] == "failed" and "train_videos_per_gesture" in job["error"]


def test_interrupted_run_is_killed(tmp_path, tracking_env, monkeypatch):
    import repro.app.jobs

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(repro.app.jobs, "run_pipeline", interrupted)  # the name the job calls
    with pytest.raises(KeyboardInterrupt):
        run_job(compose("run", SMALL), tmp_path / "x", overrides=[])
    [run] = _runs(tracking_env)
    assert run.info.status == "KILLED"
    assert json.loads((tmp_path / "x" / "job.json").read_text())["status"] == "killed"


def test_an_interrupted_job_says_killed_before_it_talks_to_mlflow(tmp_path, tracking_env, monkeypatch):
    """Issue 11, defect 7: a Ctrl-C'd sweep's launcher SIGKILLs its workers shortly after the
    SIGINT, so job.json must say `killed` before the (slow) MLflow call that ends the run."""
    import repro.app.jobs

    seen = []

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    real_end = repro.app.jobs.safe_end

    def end(tracker, status, error):
        seen.append(json.loads((tmp_path / "x" / "job.json").read_text())["status"])
        real_end(tracker, status, error)

    monkeypatch.setattr(repro.app.jobs, "run_pipeline", interrupted)
    monkeypatch.setattr(repro.app.jobs, "safe_end", end)
    with pytest.raises(KeyboardInterrupt):
        run_job(compose("run", SMALL), tmp_path / "x", overrides=[])
    assert seen == ["killed"]


def test_sigint_ends_a_real_run_killed(tmp_path, tracking_env):
    """Ctrl-C of a real `repro run` process: the MLflow run ends KILLED, exit status 130."""
    exe = Path(sys.executable).with_name("repro")
    out = tmp_path / "run"
    # A million timing repeats (a Python loop, so Ctrl-C lands between two of them; more work than
    # the default budget allows, hence budget.operations) keep the run
    # inside its pipeline for minutes, however late the background thread names the MLflow run
    # on a loaded machine: a long silhouette (one C call) ended first under load 10 and the run
    # finished with exit 0. The test's stage cache (REPRO_CACHE_DIR of tracking_env) is its own.
    small = [o for o in SMALL if not o.startswith("metrics.timing_repeats=")]
    args = [str(exe), "run", *small, "metrics.timing_repeats=1000000", "budget.operations=1e12", f"hydra.run.dir={out}"]
    proc = subprocess.Popen(args, env={**os.environ, **tracking_env}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    # Interrupt once the data stage is stored in the (private, so always cold) cache: the run is
    # then inside the pipeline, whatever the machine's speed. A fixed delay after the MLflow run
    # appeared raced: it could land inside MLflow's own set-up or after the pipeline had finished.
    data_entries = Path(tracking_env["REPRO_CACHE_DIR"]) / "data"
    deadline = time.time() + 120
    # (and once the MLflow run, opened in a background thread, is named in job.json)
    def live_run():
        try:
            return json.loads((out / "job.json").read_text()).get("mlflow_run_id")
        except (OSError, ValueError):
            return None

    try:
        while time.time() < deadline and proc.poll() is None:
            if list(data_entries.glob("*/*/manifest.json")) and live_run():
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()[0]
        job = json.loads((out / "job.json").read_text())
        assert job.get("mlflow_run_id"), job
        proc.send_signal(signal.SIGINT)
        # Python raises KeyboardInterrupt between bytecodes; a stage before the timing loop may
        # be inside one C call when the signal comes
        output, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:  # a failed wait: the million repeats must not outlive the test
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, output
    run = _client(tracking_env).get_run(job["mlflow_run_id"])
    assert run.info.status == "KILLED", output
    assert json.loads((out / "job.json").read_text())["status"] == "killed"
    assert not (out / "results.json").exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_real_mlflow_server(tmp_path, mlflow_template_db):
    """`repro run tracking.uri=http://127.0.0.1:PORT` against a real `mlflow server`."""
    import shutil

    db = tmp_path / "server.db"
    shutil.copyfile(mlflow_template_db, db)
    port = _free_port()
    server = subprocess.Popen(
        [str(Path(sys.executable).with_name("mlflow")), "server", "--host", "127.0.0.1", "--port", str(port),
         "--backend-store-uri", f"sqlite:///{db}", "--artifacts-destination", str(tmp_path / "artifacts"),
         "--workers", "1"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
        # the server's job runner (for GenAI jobs) triples its start-up time and is not needed
        env={**os.environ, "MLFLOW_SERVER_ENABLE_JOB_EXECUTION": "false"},
    )
    uri = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 90
        while True:
            try:
                with urllib.request.urlopen(f"{uri}/health", timeout=2) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            assert server.poll() is None, server.stdout.read()
            assert time.time() < deadline, "mlflow server did not come up"
            time.sleep(0.3)
        out = tmp_path / "run"
        proc = run_cli("run", *SMALL, f"tracking.uri={uri}", "tracking.experiment_name=server-test",
                       f"hydra.run.dir={out}", env={"REPRO_CACHE_DIR": str(tmp_path / "cache")})
        assert proc.returncode == 0, proc.stderr[-3000:]
        from mlflow import MlflowClient

        client = MlflowClient(tracking_uri=uri)
        exp = client.get_experiment_by_name("server-test")
        [run] = client.search_runs([exp.experiment_id])
        results = json.loads((out / "results.json").read_text())
        assert run.info.status == "FINISHED"
        assert run.data.metrics["silhouette_train"] == pytest.approx(results["metrics"]["silhouette_train"])
        assert run.data.params["data.synth.n_frames"] == "60"
        assert run.data.tags["repro.dataset_sha256"] == results["dataset_sha256"]
        names = {f.path for f in client.list_artifacts(run.info.run_id)}
        assert {"results.json", "config.yaml", "claims.md"} <= names
        # the dataset's lineage: log_inputs with the dataset's sha256
        [dataset] = [d.dataset for d in run.inputs.dataset_inputs]
        assert dataset.digest == results["dataset_sha256"][:36]
        assert json.loads(dataset.profile)["sha256"] == results["dataset_sha256"]
        assert not [k for k in run.data.params if k.startswith(("robot.", "video."))]  # groups this run does not use
        # the report finds the run from job.json, shows its id and how to browse it, and is
        # attached to the run as an artefact
        from repro.app.report.build import build_report

        index = build_report(out, tmp_path / "report")
        md = index.with_name("report.md").read_text()
        assert run.info.run_id in md and uri in md
        assert {f.path for f in client.list_artifacts(run.info.run_id, "report")} == {"report/index.html", "report/report.md"}
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(server.pid, signal.SIGKILL)
            server.wait()
    assert server.returncode is not None


def test_unreachable_server_fails_fast_and_clearly(tmp_path):
    port = _free_port()  # nothing listens there
    start = time.time()
    proc = run_cli("run", *SMALL, f"tracking.uri=http://127.0.0.1:{port}", f"hydra.run.dir={tmp_path}",
                   env={"MLFLOW_HTTP_REQUEST_MAX_RETRIES": "0"})
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "cannot log to MLflow" in proc.stderr and "Traceback" not in proc.stderr
    assert time.time() - start < 60
    assert not (tmp_path / "results.json").exists()


def test_tracking_none_does_not_import_mlflow(tmp_path):
    code = (
        "import sys; from repro.app.cli import main; "
        f"main(['run', *{SMALL!r}, 'tracking=none', 'hydra.run.dir={tmp_path}']); "
        "print('MLFLOW' if 'mlflow' in sys.modules else 'NO-MLFLOW')"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().endswith("NO-MLFLOW")
    assert (tmp_path / "results.json").exists()


# --------------------------------------------------------------------------- store creation

_INTERRUPT_STORES = """
import json, os, signal, sys, time
from pathlib import Path

import mlflow  # noqa: F401 -- imported once: each forked child only creates its store
from repro.app.mlflow_store import get_client


def create(uri, delay):
    # (seconds until SIGINT or until done, exit status: 130 = interrupted inside get_client)
    pid = os.fork()
    if pid == 0:
        try:
            get_client(uri)
        except KeyboardInterrupt:
            os._exit(130)
        os._exit(0)
    start = time.monotonic()
    if delay is not None:
        time.sleep(delay)
        os.kill(pid, signal.SIGINT)
    _, status = os.waitpid(pid, 0)
    return time.monotonic() - start, os.waitstatus_to_exitcode(status)


root = Path(sys.argv[1])
creation, _ = create(f"sqlite:///{root / 'whole.db'}", None)  # uninterrupted
moments = []
for i in range(20):
    db = root / f"s{i:02d}" / "mlruns.db"
    db.parent.mkdir()
    _, status = create(f"sqlite:///{db}", creation * 1.2 * i / 19)  # first statement to past the end
    moments.append({"db": str(db), "status": status})
print(json.dumps({"creation_s": creation, "moments": moments}))
"""

_USE_STORES = """
import sys
from repro.app.mlflow_store import experiment_id, get_client
for uri in sys.argv[1:]:
    client = get_client(uri)
    run = client.create_run(experiment_id(client, uri, "repro"))
    client.set_terminated(run.info.run_id)
    print("usable", uri, flush=True)
"""


def _head_revision():
    from mlflow.store.db.utils import _get_latest_schema_revision

    return _get_latest_schema_revision()


def _revision(db: Path):
    import sqlite3

    con = sqlite3.connect(db)
    try:
        return con.execute("SELECT version_num FROM alembic_version").fetchone()[0]
    finally:
        con.close()


@pytest.mark.slow
def test_interrupting_a_fresh_store_at_20_moments_never_breaks_it(tmp_path):
    """Defect 5: Ctrl-C during the first use of a new SQLite store (3 of 7 tries) left a
    half-migrated schema that failed every later run.

    A fresh store's creation is interrupted (SIGINT) at 20 increasing moments from its first
    statement to past its end, by a driver that imports mlflow once and forks a child per
    moment (so machine load cannot move the moments into the import). After each: the store is
    absent with nothing beside it but the lock file (the state of a new directory), or complete.
    Then the next run must be able to use every complete store and to create absent ones (two
    are created; the others are in the same state byte for byte)."""
    driver = subprocess.run([sys.executable, "-c", _INTERRUPT_STORES, str(tmp_path)],
                            capture_output=True, text=True, timeout=900)
    assert driver.returncode == 0, driver.stderr[-2000:]
    moments = json.loads(driver.stdout.strip().splitlines()[-1])["moments"]
    head = _head_revision()
    complete, absent = [], []
    for i, m in enumerate(moments):
        db = Path(m["db"])
        if db.exists():
            assert _revision(db) == head, f"moment {i}: half-migrated store {db}"
            complete.append(db)
        else:
            left = {p.name for p in db.parent.iterdir()}
            assert left <= {"mlruns.db.lock"}, f"moment {i}: leftovers {left}"
            absent.append(db)
    interrupted = sum(m["status"] == 130 for m in moments)
    assert interrupted >= 10, f"only {interrupted} of 20 interrupts landed while the store was being created"
    uris = [f"sqlite:///{db}" for db in complete + absent[:2]]
    check = subprocess.run([sys.executable, "-c", _USE_STORES, *uris], capture_output=True, text=True, timeout=600)
    assert check.returncode == 0, check.stderr[-2000:]
    assert check.stdout.count("usable") == len(uris)


def test_store_is_created_under_its_name_only_when_complete(tmp_path, monkeypatch):
    """An interrupt inside the migrations (here: raised from them) leaves no file under the
    store's name and no temporary file; the next opening creates a complete store."""
    import mlflow.store.db.utils as db_utils

    from repro.app import mlflow_store

    db = tmp_path / "mlruns.db"
    real = db_utils._upgrade_db

    def interrupted(engine):
        real(engine)
        raise KeyboardInterrupt

    monkeypatch.setattr(db_utils, "_upgrade_db", interrupted)
    with pytest.raises(KeyboardInterrupt):
        mlflow_store.ensure_sqlite_store(db)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    monkeypatch.setattr(db_utils, "_upgrade_db", real)
    mlflow_store.ensure_sqlite_store(db)
    assert _revision(db) == _head_revision()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mlruns.db"]


def test_half_migrated_store_without_runs_is_replaced_and_with_runs_named(tmp_path, mlflow_template_db):
    import shutil
    import sqlite3

    from mlflow import MlflowClient

    from repro.errors import ConfigError
    from repro.app.mlflow_store import ensure_sqlite_store

    def set_back(db):
        con = sqlite3.connect(db)
        con.execute("UPDATE alembic_version SET version_num = 'an-older-revision'")
        con.commit()
        con.close()

    empty = tmp_path / "empty.db"
    shutil.copyfile(mlflow_template_db, empty)
    set_back(empty)
    ensure_sqlite_store(empty)
    assert _revision(empty) == _head_revision()

    used = tmp_path / "used.db"
    shutil.copyfile(mlflow_template_db, used)
    client = MlflowClient(tracking_uri=f"sqlite:///{used}")
    client.create_run("0")
    client._tracking_client.store.engine.dispose()
    set_back(used)
    before = used.read_bytes()
    with pytest.raises(ConfigError, match=r"used\.db: MLflow store schema is at revision an-older-revision.*1 run"):
        ensure_sqlite_store(used)
    assert used.read_bytes() == before  # a store holding runs is never touched

    foreign = tmp_path / "other.db"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE accounts (id INTEGER)")
    con.commit()
    con.close()
    with pytest.raises(ConfigError, match="not an MLflow store"):
        ensure_sqlite_store(foreign)
    garbage = tmp_path / "garbage.db"
    garbage.write_bytes(b"not a database at all" * 100)
    with pytest.raises(ConfigError, match="not a readable SQLite database"):
        ensure_sqlite_store(garbage)


def test_a_single_run_reaps_a_sigkilled_run(tmp_path, tracking_env):
    """Defect 7 (issue 11): a run whose process died without ending it (SIGKILL) is marked
    KILLED by the next single `repro run` on this host, not only by the next sweep."""
    from repro.app.mlflow_store import experiment_id

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()  # a pid that no longer exists (pids are not reused this quickly)
    client = _client(tracking_env)
    exp_id = experiment_id(client, tracking_env["MLFLOW_TRACKING_URI"], "repro")
    stale = client.create_run(exp_id, tags={"repro.host": socket.gethostname(), "repro.pid": str(dead.pid)})
    alive = client.create_run(exp_id, tags={"repro.host": socket.gethostname(), "repro.pid": str(os.getpid())})
    assert client.get_run(stale.info.run_id).info.status == "RUNNING"

    res = run_cli("run", *SMALL, "notes.enabled=false", f"hydra.run.dir={tmp_path / 'r'}", env=tracking_env)
    assert res.returncode == 0, res.stderr
    assert client.get_run(stale.info.run_id).info.status == "KILLED"
    assert "killed" in client.get_run(stale.info.run_id).data.tags["repro.error"]
    assert client.get_run(alive.info.run_id).info.status == "RUNNING", "a live process's run is left alone"
