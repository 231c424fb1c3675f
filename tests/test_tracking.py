"""MLflow tracking of `repro run`: what is logged, honest status, a real `mlflow server`."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from repro.app.jobs import run_job
from repro.app.run_record import flatten, run_label

from conftest import SMALL, compose, run_cli
from mlflow_server import MlflowServer, free_port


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
    assert job["tracking"]["status"] == "logged" and t["repro.record_id"] == job["record_id"]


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
    assert "train_videos_per_gesture=0 is not allowed: expected an integer >= 1" in run.data.tags["repro.error"]
    text = _client(tracking_env).download_artifacts(run.info.run_id, "error.txt", str(tmp_path))
    assert "ConfigError" in Path(text).read_text()
    assert not (tmp_path / "bad" / "results.json").exists()
    job = json.loads((tmp_path / "bad" / "job.json").read_text())
    assert job["status"] == "failed" and "train_videos_per_gesture" in job["error"]


def test_an_interrupted_run_is_recorded_killed_on_disk_and_repro_log_logs_it_killed(tmp_path, tracking_env, monkeypatch):
    """Ctrl-C: job.json says killed before anything else (a sweep's launcher SIGKILLs its workers
    soon after the SIGINT), and no MLflow call is made; `repro log` records the run KILLED later."""
    import repro.app.jobs
    from repro.app.tracking import log_directory

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(repro.app.jobs, "run_pipeline", interrupted)  # the name the job calls
    monkeypatch.setattr(repro.app.jobs, "log_finished", lambda *a, **k: pytest.fail("logged while interrupted"))
    with pytest.raises(KeyboardInterrupt):
        run_job(compose("run", SMALL), tmp_path / "x", overrides=[])
    job = json.loads((tmp_path / "x" / "job.json").read_text())
    assert job["status"] == "killed" and job["tracking"]["status"] == "pending"
    assert _runs(tracking_env) == []
    assert log_directory(tmp_path / "x")["status"] == "logged"
    [run] = _runs(tracking_env)
    assert run.info.status == "KILLED" and "interrupted" in run.data.tags["repro.error"]


def test_sigint_of_a_real_run_exits_130_and_leaves_it_killed(tmp_path, tracking_env):
    """Ctrl-C of a real `repro run` process inside its pipeline: exit status 130, job.json
    killed, no results.json, nothing in MLflow until `repro log`."""
    exe = Path(sys.executable).with_name("repro")
    out = tmp_path / "run"
    # A million timing repeats (a Python loop, so Ctrl-C lands between two of them; more work than
    # the default budget allows, hence budget.operations) keep the run inside its pipeline for
    # minutes on any machine.
    small = [o for o in SMALL if not o.startswith("metrics.timing_repeats=")]
    args = [str(exe), "run", *small, "metrics.timing_repeats=1000000", "budget.operations=1e12", f"hydra.run.dir={out}"]
    proc = subprocess.Popen(args, env={**os.environ, **tracking_env}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    # Interrupt once the data stage is stored in the (private, so always cold) cache: the run is
    # then inside the pipeline, whatever the machine's speed.
    data_entries = Path(tracking_env["REPRO_CACHE_DIR"]) / "data"
    deadline = time.time() + 120
    try:
        while time.time() < deadline and proc.poll() is None and not list(data_entries.glob("*/*/manifest.json")):
            time.sleep(0.02)
        assert proc.poll() is None, proc.communicate()[0]
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=180)
    finally:
        if proc.poll() is None:  # a failed wait: the million repeats must not outlive the test
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, output
    assert json.loads((out / "job.json").read_text())["status"] == "killed"
    assert not (out / "results.json").exists()
    assert _runs(tracking_env) == []
    logged = run_cli("log", str(out), env=tracking_env)
    assert logged.returncode == 0, logged.stderr
    assert [r.info.status for r in _runs(tracking_env)] == ["KILLED"]


def test_real_mlflow_server(tmp_path, mlflow_template_db):
    """A `repro run` whose tracking.uri points at nothing ends ok (exit 0, results.json, one
    warning line naming the URI, job.json `pending`); once an `mlflow server` listens there,
    `repro log` logs it, and a second `repro log` adds nothing (one run). Then a run against the
    live server is logged completely and its report attached."""
    import shutil

    db = tmp_path / "server.db"
    shutil.copyfile(mlflow_template_db, db)
    server = MlflowServer(db, tmp_path / "artifacts")
    uri = server.uri
    env = {"REPRO_CACHE_DIR": str(tmp_path / "cache")}
    away = tmp_path / "away"
    start = time.time()
    proc = run_cli("run", *SMALL, f"tracking.uri={uri}", "tracking.experiment_name=server-test",
                   "tracking.retry_budget_s=2", f"hydra.run.dir={away}", env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert time.time() - start < 120
    said = proc.stdout + proc.stderr  # Hydra's console log is stdout
    warnings = [line for line in said.splitlines() if "not in MLflow" in line]
    assert len(warnings) == 1 and uri in warnings[0] and "repro log" in warnings[0], said[-3000:]
    assert "Traceback" not in said
    results = json.loads((away / "results.json").read_text())
    job = json.loads((away / "job.json").read_text())
    assert job["status"] == "ok" and job["tracking"]["status"] == "pending" and uri in job["tracking"]["error"]
    try:
        server.start()
        client = server.client()
        for _ in range(2):
            logged = run_cli("log", str(away), env=env)
            assert logged.returncode == 0, logged.stderr[-3000:]
            exp = client.get_experiment_by_name("server-test")
            [run] = client.search_runs([exp.experiment_id])
            assert run.info.status == "FINISHED"
            assert run.data.metrics["silhouette_train"] == pytest.approx(results["metrics"]["silhouette_train"])
            assert json.loads((away / "job.json").read_text())["tracking"]["status"] == "logged"
        assert len(client.get_metric_history(run.info.run_id, "silhouette_train")) == 1  # completed, not re-logged

        out = tmp_path / "run"
        proc = run_cli("run", *SMALL, f"tracking.uri={uri}", "tracking.experiment_name=server-test",
                       f"hydra.run.dir={out}", env=env)
        assert proc.returncode == 0, proc.stderr[-3000:]
        run = client.get_run(json.loads((out / "job.json").read_text())["mlflow_run_id"])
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
        server.stop()


# A server that accepts connections and never answers: a request to it hangs until its timeout.
_HANGING_SERVER = """
import socket, sys, time
s = socket.socket()
s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
s.bind(("127.0.0.1", 0))
s.listen(64)
print(s.getsockname()[1], flush=True)
held = []
while True:
    conn, _ = s.accept()
    held.append(conn)
"""


def test_sigkill_while_logging_leaves_the_record_complete_and_repro_log_completes_it(tmp_path, tracking_env):
    """Issue 21 part 5: SIGKILL just after results.json left job.json `running`. Now the final
    status is on disk before any copy: a run killed while it logs (to a server that never
    answers) has job.json `ok`, its results intact, and `repro log` logs it; `repro report`
    reads it as a complete run."""
    from repro.run.manifest import run_dir_problem

    hang = subprocess.Popen([sys.executable, "-c", _HANGING_SERVER], stdout=subprocess.PIPE, text=True)
    try:
        port = int(hang.stdout.readline())
        out = tmp_path / "run"
        proc = subprocess.Popen([str(Path(sys.executable).with_name("repro")), "run", *SMALL,
                                 f"tracking.uri=http://127.0.0.1:{port}", "tracking.request_timeout_s=600",
                                 "tracking.retry_budget_s=600", f"hydra.run.dir={out}"],
                                env={**os.environ, **tracking_env}, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True)
        deadline = time.time() + 240
        while not (out / "job.json").is_file() or json.loads((out / "job.json").read_text())["status"] != "ok":
            assert proc.poll() is None, proc.stderr.read()[-3000:]
            assert time.time() < deadline, "the run did not finish its record"
            time.sleep(0.05)
        time.sleep(1.0)  # inside the logging: the hanging server holds its first request
        assert proc.poll() is None, "the run ended although its tracking server never answers"
        proc.kill()
        proc.wait()
    finally:
        hang.kill()
        hang.wait()
    job = json.loads((out / "job.json").read_text())
    assert job["status"] == "ok" and job["tracking"]["status"] == "pending"
    results = json.loads((out / "results.json").read_text())
    assert results["run_key"] == job["run_key"] and run_dir_problem(out) is None
    logged = run_cli("log", str(out), "--uri", tracking_env["MLFLOW_TRACKING_URI"], env=tracking_env)
    assert logged.returncode == 0, logged.stderr[-3000:]
    [run] = _runs(tracking_env)
    assert run.info.status == "FINISHED" and run.data.tags["repro.record_id"] == job["record_id"]
    assert run.data.metrics["silhouette_train"] == pytest.approx(results["metrics"]["silhouette_train"])


def test_unreachable_server_costs_no_result(tmp_path):
    """Nothing listens at the URI: the run ends ok within its retry budget, with its results,
    one warning line and the pending marker."""
    port = free_port()  # nothing listens there
    start = time.time()
    proc = run_cli("run", *SMALL, f"tracking.uri=http://127.0.0.1:{port}", "tracking.retry_budget_s=1",
                   f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert time.time() - start < 60
    said = proc.stdout + proc.stderr  # Hydra's console log is stdout
    warning = [line for line in said.splitlines() if "WARNING" in line]
    assert len(warning) == 1 and f"http://127.0.0.1:{port}: connection refused" in warning[0], said[-2000:]
    assert "Traceback" not in said
    assert json.loads((tmp_path / "results.json").read_text())["run_key"]
    job = json.loads((tmp_path / "job.json").read_text())
    assert job["status"] == "ok" and job["tracking"] == {**job["tracking"], "status": "pending",
                                                           "uri": f"http://127.0.0.1:{port}"}


def test_retries_back_off_and_stop_within_the_budget(monkeypatch):
    from repro.app import tracking_run

    calls = []

    def flaky():
        calls.append(time.monotonic())
        if len(calls) < 3:
            raise ConnectionError("refused")
        return "done"

    assert tracking_run._retrying(flaky, time.monotonic() + 30) == "done"
    gaps = [b - a for a, b in zip(calls, calls[1:])]
    assert len(calls) == 3 and 0.4 < gaps[0] < gaps[1] < 3  # 0.5 s, then 1 s
    calls.clear()
    start = time.monotonic()
    def down():
        calls.append(time.monotonic())
        raise ConnectionError("down")

    with pytest.raises(ConnectionError):
        tracking_run._retrying(down, time.monotonic() + 2)
    assert time.monotonic() - start < 3 and len(calls) == 3  # at 0, 0.5 and 1.5 s; the next would pass 2 s
    from repro.errors import ConfigError

    tries = []

    def permanent():
        tries.append(1)
        raise ConfigError("not an MLflow store")

    with pytest.raises(ConfigError):
        tracking_run._retrying(permanent, time.monotonic() + 30)
    assert len(tries) == 1  # another attempt cannot fix it
    start = time.monotonic()
    with pytest.raises(TimeoutError):
        tracking_run._retrying(lambda: time.sleep(30), time.monotonic() + 0.5)  # a request that never returns
    assert time.monotonic() - start < 2


def test_a_full_sqlite_store_is_one_line_naming_it(tmp_path, mlflow_template_db, caplog):
    """Issue 21 part 5: an SQLite tracking store on a full disk gave 3 lines of SQL. SQLite's own
    "database or disk is full" (max_page_count pinned to the store's size, what a full file
    system gives) is now one warning line naming the store's file; the run stays complete."""
    import shutil
    import sqlite3

    from sqlalchemy import event
    from sqlalchemy.engine import Engine

    from repro.app.tracking import log_directory

    out = tmp_path / "run"
    assert run_job(compose("run", SMALL + ["tracking=none"]), out, overrides=[])["status"] == "ok"
    db = tmp_path / "full" / "mlruns.db"
    db.parent.mkdir()
    shutil.copyfile(mlflow_template_db, db)
    con = sqlite3.connect(db)
    pages = con.execute("PRAGMA page_count").fetchone()[0]
    con.close()

    def pin(dbapi_connection, record):
        if isinstance(dbapi_connection, sqlite3.Connection) and str(db) in str(
                dbapi_connection.execute("PRAGMA database_list").fetchone()[2]):
            dbapi_connection.execute(f"PRAGMA max_page_count = {pages}")

    event.listen(Engine, "connect", pin)
    try:
        with caplog.at_level("WARNING", logger="repro.app.tracking"):
            done = log_directory(out, uri=f"sqlite:///{db}", budget_s=0)
    finally:
        event.remove(Engine, "connect", pin)
    assert done["status"] == "pending", done
    assert done["error"].startswith(f"{db}: the SQLite tracking store cannot grow (database or disk is full)")
    [warning] = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert "\n" not in warning and str(db) in warning and "[SQL" not in warning
    job = json.loads((out / "job.json").read_text())
    assert job["status"] == "ok" and job["tracking"]["status"] == "pending" and str(db) in job["tracking"]["error"]
    assert (out / "results.json").is_file()


def test_repro_log_refuses_what_is_not_a_finished_run(tmp_path):
    (tmp_path / "running").mkdir()
    (tmp_path / "running" / "job.json").write_text(json.dumps({"status": "running", "pid": 1, "host": "h"}))
    for target, said in ((tmp_path / "nothing", "not a directory"), (tmp_path, "not a run or sweep directory"),
                         (tmp_path / "running", "says the run running")):
        proc = run_cli("log", str(target))
        assert proc.returncode == 2 and said in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
    proc = run_cli("log", str(tmp_path), "--budget", "-1")
    assert proc.returncode == 2 and "expected a number of seconds >= 0" in proc.stderr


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


def test_a_run_is_logged_by_its_logger_process_and_never_imports_mlflow_itself(tmp_path, tracking_env):
    """The run's own process hands the finished directory to its logger process (which imported
    mlflow while the run composed and computed): the run is logged, complete, and mlflow was never
    imported in the run's process. Logging in the run's process would break the second assert."""
    code = (
        "import sys; from repro.app.cli import main; "
        f"main(['run', *{SMALL!r}, 'hydra.run.dir={tmp_path / 'run'}']); "
        "print('MLFLOW' if 'mlflow' in sys.modules else 'NO-MLFLOW')"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **tracking_env})
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().endswith("NO-MLFLOW")
    job = json.loads((tmp_path / "run" / "job.json").read_text())
    assert job["tracking"]["status"] == "logged"
    [run] = _runs(tracking_env)
    assert run.info.run_id == job["mlflow_run_id"] and run.info.status == "FINISHED" and run.data.metrics


def test_a_logger_process_that_dies_leaves_the_logging_to_the_run(tmp_path, tracking_env, monkeypatch):
    """A logger process that ends without an answer (crashed, killed, no interpreter): the run's
    process logs the directory itself, once."""
    import repro.app.tracking as tracking
    from repro.app import tracking_child

    run_job(compose("run", [*SMALL, "tracking.enabled=false"]), tmp_path / "x", overrides=[])
    job_file = tmp_path / "x" / "job.json"
    job = json.loads(job_file.read_text())
    job["tracking"] = {"status": "pending", "uri": tracking_env["MLFLOW_TRACKING_URI"]}
    job_file.write_text(json.dumps(job))
    dead = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.readline(); sys.exit(3)"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    monkeypatch.setattr(tracking_child, "_child", dead)
    assert tracking.log_finished(tmp_path / "x")["status"] == "logged"
    assert dead.poll() == 3 and tracking_child._child is None
    [run] = _runs(tracking_env)
    assert json.loads(job_file.read_text())["mlflow_run_id"] == run.info.run_id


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


# --------------------------------------------------------------------------- who logs a sweep's jobs

_JOB_OF_A_LOCAL_SWEEP = """
import json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from conftest import SMALL, compose
from repro.app.jobs import run_job

sweep_dir = Path(sys.argv[2])
out = run_job(compose("run", SMALL), sweep_dir / "0", overrides=["seed=0"], multirun=True, job_num=0,
              sweep_dir=sweep_dir)
print(json.dumps({"status": out["status"], "mlflow_imported": "mlflow" in sys.modules}))
"""


def test_a_local_sweeps_job_leaves_its_run_to_the_sweeps_process(tmp_path, tracking_env):
    """A job of a sweep whose sweep.json says the sweep logs its jobs never imports mlflow and
    ends with its run pending; the sweep's process then logs it, nested under the parent, and
    notes the run in the resume index (so a rerun reuses it without a new run)."""
    from repro.app import tracking, tracking_sweep
    from repro.app.job_resume import finished_run
    from repro.store.cache import StageCache
    from repro.config.stages import TrackingConfig

    sweep_dir = tmp_path / "sweep"
    sweep_dir.mkdir()
    settings = tracking.settings_record(TrackingConfig(uri=tracking_env["MLFLOW_TRACKING_URI"]))
    state = {"sweep_id": "s1", "sweep_dir": str(sweep_dir), "sweep_key": "k1", "tracking": settings,
             "jobs_logged_by": "sweep", "cache_dir": tracking_env["REPRO_CACHE_DIR"],
             "parent": {"label": "sweep test", "params": {"seed": "0"}, "tags": {"repro.role": "sweep"}}}
    (sweep_dir / "sweep.json").write_text(json.dumps(state))
    parent_id = tracking_sweep.open_parent(sweep_dir)
    assert parent_id
    proc = subprocess.run([sys.executable, "-c", _JOB_OF_A_LOCAL_SWEEP, str(Path(__file__).parent), str(sweep_dir)],
                          capture_output=True, text=True, timeout=300, env={**os.environ, **tracking_env})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == {"status": "ok", "mlflow_imported": False}
    job = json.loads((sweep_dir / "0" / "job.json").read_text())
    assert job["status"] == "ok" and job["tracking"]["status"] == "pending" and not job.get("mlflow_run_id")

    done = tracking_sweep.log_jobs(sweep_dir)
    assert done == {"children": 1, "pending": 0, "errors": []}
    job = json.loads((sweep_dir / "0" / "job.json").read_text())
    assert job["tracking"]["status"] == "logged" and job["tracking"]["parent_run_id"] == parent_id
    run = _client(tracking_env).get_run(job["mlflow_run_id"])
    assert run.info.status == "FINISHED" and run.data.tags["mlflow.parentRunId"] == parent_id
    assert run.data.metrics["accuracy_test"] == job["metrics"]["accuracy_test"]
    entry = StageCache(tracking_env["REPRO_CACHE_DIR"], enabled=True).load("run", job["run_key"])
    assert finished_run(entry.data, settings["uri"])["run_id"] == job["mlflow_run_id"]
    # idempotent: a second pass (repro log) logs nothing new
    assert tracking_sweep.log_jobs(sweep_dir)["children"] == 1
    assert len([r for r in _runs(tracking_env) if r.data.tags.get("mlflow.parentRunId") == parent_id]) == 1


def test_which_launchers_leave_the_jobs_to_the_sweep():
    from repro.app.tracking_sweep import sweep_logs_jobs

    assert sweep_logs_jobs("hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher")
    assert sweep_logs_jobs("hydra._internal.core_plugins.basic_launcher.BasicLauncher")
    assert sweep_logs_jobs("hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher")
    assert not sweep_logs_jobs("hydra_plugins.repro_launcher.ResumingSlurmLauncher")
    assert not sweep_logs_jobs("hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher")


# --------------------------------------------------------------------------- SQLite on a network file system

_MOUNTS = """\
/dev/sda1 / ext4 rw,relatime 0 0
server:/export /mnt/shared nfs4 rw,relatime,vers=4.2 0 0
//nas/lab /mnt/lab\\040share cifs rw 0 0
tmpfs /mnt/sharedtmp tmpfs rw 0 0
"""


def test_a_sqlite_store_with_wal_on_a_network_file_system_is_refused(tmp_path, caplog):
    from repro.app.mlflow_store import check_store, file_system
    from repro.errors import ConfigError

    assert file_system("/mnt/shared/project/mlruns.db", _MOUNTS) == ("nfs4", "/mnt/shared")
    assert file_system("/mnt/lab share/x/mlruns.db", _MOUNTS) == ("cifs", "/mnt/lab share")
    assert file_system("/mnt/sharedtmp/mlruns.db", _MOUNTS) == ("tmpfs", "/mnt/sharedtmp")  # not a prefix match
    assert file_system("/home/u/mlruns.db", _MOUNTS) == ("ext4", "/")
    with pytest.raises(ConfigError) as err:
        check_store("sqlite:////mnt/shared/project/mlruns.db", mounts=_MOUNTS)
    line = str(err.value)
    assert "\n" not in line and line.startswith("/mnt/shared/project/mlruns.db: ")
    assert "nfs4" in line and "tracking.sqlite_wal=false" in line and "mlflow server" in line
    with caplog.at_level("WARNING", logger="repro.app.tracking"):
        check_store("sqlite:////mnt/shared/project/mlruns.db", sqlite_wal=False, mounts=_MOUNTS)
    assert "network file system" in caplog.text
    check_store(f"sqlite:///{tmp_path}/mlruns.db", mounts=_MOUNTS)  # a local disk: fine
    check_store("http://127.0.0.1:5000", mounts=_MOUNTS)  # a server: nothing to check here


def test_a_sweep_with_its_store_on_nfs_is_refused_before_any_job(tmp_path, monkeypatch, capsys):
    """The sweep's start checks the store once (each job would otherwise fail alike)."""
    from repro.app import mlflow_store, sweep
    from repro.config.stages import TrackingConfig

    monkeypatch.setattr(mlflow_store, "file_system", lambda path, mounts=None: ("nfs", "/mnt/shared"))
    with pytest.raises(SystemExit) as exit_:
        sweep._refuse_unsafe_store(TrackingConfig(uri=f"sqlite:///{tmp_path}/mlruns.db"))
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("repro run: error: ") and "nfs" in err and "\n" not in err
    sweep._refuse_unsafe_store(TrackingConfig(uri=f"sqlite:///{tmp_path}/mlruns.db", sqlite_wal=False))
