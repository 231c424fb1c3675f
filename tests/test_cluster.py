"""Sweeps on a real SLURM cluster and tracking on a real MLflow server on PostgreSQL.

Needs the loopback cluster of scripts/cluster/cluster.sh (`make cluster-up`, as root). When it
is not up these tests fail under CI (CI=true) and skip elsewhere, naming what is down. Each
test logs to its own MLflow experiment (or, for the concurrency test, its own fresh database
and server), its own stage cache and its own sweep directory.
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
import urllib.parse
import urllib.request
import uuid
from pathlib import Path

import pytest

from conftest import ROOT, SMALL, run_cli

# slow too: `make test-fast` leaves them out, `make test` (CI) and `make test-cluster` run them
pytestmark = [pytest.mark.cluster, pytest.mark.slow]

SCRIPT = ROOT / "scripts" / "cluster" / "cluster.sh"
# Small jobs: no people split, no baselines (each SLURM job then takes ~4 s of CPU).
FAST = [o for o in SMALL if not o.startswith("data.synth.splits.people_")] + [
    "data.synth.splits.people_persons=0", "baseline=none"]


# --------------------------------------------------------------------------- the cluster

def _settings() -> dict[str, str]:
    out = subprocess.run([str(SCRIPT), "env"], capture_output=True, text=True, check=True).stdout
    return dict(line.split("=", 1) for line in out.splitlines() if "=" in line)


@pytest.fixture(scope="module")
def cluster() -> dict[str, str]:
    """The cluster's settings, once `cluster.sh check` says every part is up."""
    check = subprocess.run([str(SCRIPT), "check"], capture_output=True, text=True)
    if check.returncode != 0:
        reason = ("the local SLURM cluster / MLflow server is not up (`make cluster-up` as root):\n"
                  + check.stdout + check.stderr)
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(reason, pytrace=False)
        pytest.skip(reason)
    settings = _settings()
    settings["uri"] = f"http://127.0.0.1:{settings['REPRO_MLFLOW_PORT']}"
    return settings


def _sacct(job_ids: list[str]) -> dict[str, str]:
    """SLURM job id -> final state, from the accounting database."""
    out = subprocess.run(["sacct", "-n", "-X", "-P", "-j", ",".join(job_ids), "-o", "JobID,State"],
                         capture_output=True, text=True, check=True).stdout
    return dict(line.split("|")[:2] for line in out.splitlines() if line)


def _final_states(job_ids: list[str], timeout: float = 60) -> dict[str, str]:
    """:func:`_sacct` once no job is pending or running any more: the sweep learns that a job
    ended from its result file, slurmdbd may record the end a moment later."""
    deadline = time.monotonic() + timeout
    while True:
        states = _sacct(job_ids)
        if len(states) >= len(job_ids) and not any(s in ("PENDING", "RUNNING", "COMPLETING") for s in states.values()):
            return states
        assert time.monotonic() < deadline, f"jobs still not ended in sacct after {timeout} s: {states}"
        time.sleep(0.5)


def _attempts(sweep_dir: Path) -> list[Path]:
    """Submitit folders of the sweep, one per attempt (conf/hydra/launcher/slurm.yaml), oldest first."""
    return sorted(p for p in (sweep_dir / ".submitit").iterdir() if p.is_dir())


def _slurm_ids(attempt: Path) -> list[str]:
    """SLURM job ids submitted in one attempt (submitit writes <id>/<id>_submitted.pkl per job)."""
    return sorted(p.parent.name for p in attempt.glob("*/*_submitted.pkl"))


# --------------------------------------------------------------------------- MLflow REST API

def _rest(uri: str, endpoint: str, body: dict | None = None, query: dict | None = None) -> dict:
    url = f"{uri}/api/2.0/mlflow/{endpoint}" + (f"?{urllib.parse.urlencode(query)}" if query else "")
    data = json.dumps(body).encode() if body is not None else None
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as resp:
        return json.loads(resp.read())


def _experiment_id(uri: str, name: str) -> str:
    return _rest(uri, "experiments/get-by-name", query={"experiment_name": name})["experiment"]["experiment_id"]


def _runs(uri: str, experiment_ids: list[str]) -> list[dict]:
    runs, token = [], None
    while True:
        body = {"experiment_ids": experiment_ids, "max_results": 1000, **({"page_token": token} if token else {})}
        page = _rest(uri, "runs/search", body)
        runs += page.get("runs", [])
        token = page.get("next_page_token")
        if not token:
            return runs


def _tags(run: dict) -> dict[str, str]:
    return {t["key"]: t["value"] for t in run["data"].get("tags", [])}


def _metrics(run: dict) -> dict[str, float]:
    return {m["key"]: m["value"] for m in run["data"].get("metrics", [])}


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _env(tmp_path: Path, cluster: dict) -> dict[str, str]:
    return {"REPRO_CACHE_DIR": str(tmp_path / "cache"), "MLFLOW_TRACKING_URI": cluster["uri"]}


def _sweep_args(cluster: dict, experiment: str, sweep_dir: Path, *overrides: str) -> list[str]:
    return ["run", "-m", "hydra/launcher=slurm", *FAST, *overrides, f"tracking.uri={cluster['uri']}",
            f"tracking.experiment_name={experiment}", f"hydra.sweep.dir={sweep_dir}"]


# --------------------------------------------------------------------------- tests

def _listening(ports: set[int]) -> dict[int, set[str]]:
    """Port -> local addresses it is listening on (IPv4 and IPv6), from /proc/net/tcp*."""
    found: dict[int, set[str]] = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as fh:
            for line in fh.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                addr, port = local.split(":")
                if state == "0A" and int(port, 16) in ports:  # 0A = LISTEN
                    found.setdefault(int(port, 16), set()).add(addr)
    return found


def test_up_is_idempotent_and_listens_on_loopback_only(cluster):
    """A second `up` starts nothing, and every daemon's port is bound to 127.0.0.1 alone."""
    up = subprocess.run([str(SCRIPT), "up"], capture_output=True, text=True, timeout=120)
    assert up.returncode == 0, up.stderr
    assert "munged up" not in up.stdout and "slurmctld up" not in up.stdout and "started" not in up.stdout
    ports = {int(cluster[k]) for k in ("REPRO_SLURMCTLD_PORT", "REPRO_SLURMD_PORT", "REPRO_SLURMDBD_PORT",
                                       "REPRO_PG_PORT", "REPRO_MLFLOW_PORT")}
    listening = _listening(ports)
    assert set(listening) == ports
    assert all(addrs == {"0100007F"} for addrs in listening.values()), listening  # 127.0.0.1, little-endian hex


def test_sweep_through_sbatch_with_a_failing_job(tmp_path, cluster):
    """4 SLURM jobs (2 seeds x a good and an impossible training size): sacct COMPLETED for all
    (a failing job records its failure and exits normally), the server holds the parent and 4
    children with honest statuses and the jobs' metrics, summary/aggregate are written."""
    experiment = f"cluster-sweep-{uuid.uuid4().hex[:8]}"
    sweep_dir = tmp_path / "sweep"
    proc = run_cli(*_sweep_args(cluster, experiment, sweep_dir, "seed=1,2",
                                "data.synth.splits.train_videos_per_gesture=6,0"),
                   env=_env(tmp_path, cluster), cwd=tmp_path, timeout=300)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "2 of 4 jobs did not succeed" in proc.stderr

    [attempt] = _attempts(sweep_dir)
    ids = _slurm_ids(attempt)
    assert len(ids) == 4
    assert _final_states(ids) == {i: "COMPLETED" for i in ids}
    for i in ids:  # each job ran under submitit on the node (its log names the SLURM job)
        assert (attempt / i / f"{i}_0_log.out").is_file()

    rows = _rows(sweep_dir / "summary.csv")
    status = {(r["seed"], r["data.synth.splits.train_videos_per_gesture"]): r for r in rows}
    assert {k: r["status"] for k, r in status.items()} == {
        ("1", "6"): "ok", ("2", "6"): "ok", ("1", "0"): "failed", ("2", "0"): "failed"}
    assert all("train_videos_per_gesture=0 is not allowed: expected an integer >= 1" in status[(s, "0")]["error"] for s in "12")
    agg = {r["data.synth.splits.train_videos_per_gesture"]: r for r in _rows(sweep_dir / "aggregate.csv")}
    assert agg["6"]["accuracy_test_n"] == "2" and agg["0"]["n_failed"] == "2"

    runs = _runs(cluster["uri"], [_experiment_id(cluster["uri"], experiment)])
    [parent] = [r for r in runs if _tags(r).get("repro.role") == "sweep"]
    assert parent["info"]["status"] == "FAILED" and _metrics(parent)["n_failed"] == 2
    assert _tags(parent)["repro.launcher"] == "ResumingSlurmLauncher"
    children = {r["info"]["run_id"]: r for r in runs if _tags(r).get("mlflow.parentRunId") == parent["info"]["run_id"]}
    assert len(children) == 4 and len(runs) == 5
    for key, row in status.items():
        run = children[row["mlflow_run_id"]]
        if row["status"] == "ok":
            results = json.loads((Path(row["output_dir"]) / "results.json").read_text())
            assert run["info"]["status"] == "FINISHED"
            assert _metrics(run)["accuracy_test"] == pytest.approx(results["metrics"]["accuracy_test"])
            assert _metrics(run)["silhouette_train"] == pytest.approx(results["metrics"]["silhouette_train"])
        else:
            assert run["info"]["status"] == "FAILED"
            assert "train_videos_per_gesture" in _tags(run)["repro.error"]


def _cancel_midway(tmp_path: Path, cluster: dict, experiment: str, sweep_dir: Path, args: list[str]):
    """Start the 4-job sweep, scancel it once 2 SLURM tasks COMPLETED, wait until every task's
    process has ended. Returns (attempt folder, jobs registered "ok"), or None when every task
    ran to its end anyway (a running task can outlive scancel and the sweep then completes),
    which leaves nothing to resume."""
    env = {**os.environ, **_env(tmp_path, cluster)}
    exe = str(Path(sys.executable).with_name("repro"))
    first = subprocess.Popen([exe, *args], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)

    def job_status() -> dict[int, str]:
        out = {}
        for path in sweep_dir.glob("*/job.json"):
            try:
                out[int(path.parent.name)] = json.loads(path.read_text())["status"]
            except (ValueError, KeyError):  # being rewritten
                pass
        return out

    # "midway": two SLURM tasks COMPLETED (not merely their job.json written), the rest not
    deadline = time.monotonic() + 180
    while not (sweep_dir / ".submitit").is_dir() or not _slurm_ids(_attempts(sweep_dir)[0]):
        assert first.poll() is None, first.stderr.read()[-3000:]
        assert time.monotonic() < deadline, "nothing was submitted"
        time.sleep(0.2)
    [attempt] = _attempts(sweep_dir)
    [array_id] = {i.split("_")[0] for i in _slurm_ids(attempt)}
    while list(_sacct([array_id]).values()).count("COMPLETED") < 2:
        assert first.poll() is None, first.stderr.read()[-3000:]
        assert time.monotonic() < deadline, f"2 jobs did not complete in time: {_sacct([array_id])}"
        time.sleep(0.2)
    subprocess.run(["scancel", array_id], check=True)
    _, err = first.communicate(timeout=120)
    if first.returncode == 0:  # the tasks still running outlived the cancel and the sweep completed
        assert [r["status"] for r in _rows(sweep_dir / "summary.csv")] == ["ok"] * 4, err[-3000:]
        return None
    # sacct says CANCELLED at once, but a running task's process lives on until it ends or is
    # killed and may still register its result: count the finished jobs once squeue lists
    # none of the array's tasks (not even completing)
    deadline = time.monotonic() + 120
    while subprocess.run(["squeue", "-h", "-j", array_id], capture_output=True, text=True).stdout.strip():
        assert time.monotonic() < deadline, "the cancelled tasks did not end"
        time.sleep(0.5)
    states = _final_states([array_id])  # one row per task that ran, one for the tasks never started
    assert all(s == "COMPLETED" or s.startswith("CANCELLED") for s in states.values()), states
    done = {n for n, s in job_status().items() if s == "ok"}
    assert len(done) >= 2, f"not cancelled midway: {job_status()}"
    return None if len(done) == 4 else (attempt, done)


def test_sbatch_jobs_during_a_server_outage_end_ok_and_repro_log_completes_them(tmp_path, cluster):
    """The sweep's tracking server is away (nothing listens at its URI) while 2 SLURM jobs run:
    every job still ends ok (exit 0, sacct COMPLETED), its run pending; `repro log SWEEP_DIR
    --uri <the real server>` then leaves one FINISHED parent with the 2 FINISHED children."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        away = f"http://127.0.0.1:{s.getsockname()[1]}"
    experiment = f"cluster-outage-{uuid.uuid4().hex[:8]}"
    sweep_dir = tmp_path / "sweep"
    args = [a if not a.startswith("tracking.uri=") else f"tracking.uri={away}"
            for a in _sweep_args(cluster, experiment, sweep_dir, "seed=5,6")] + ["tracking.retry_budget_s=1"]
    proc = run_cli(*args, env=_env(tmp_path, cluster), cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    [attempt] = _attempts(sweep_dir)
    assert set(_final_states(_slurm_ids(attempt)).values()) == {"COMPLETED"}
    jobs = [json.loads(p.read_text()) for p in sorted(sweep_dir.glob("*/job.json"))]
    assert [(j["status"], j["tracking"]["status"]) for j in jobs] == [("ok", "pending")] * 2
    logged = run_cli("log", str(sweep_dir), "--uri", cluster["uri"], env=_env(tmp_path, cluster), cwd=tmp_path)
    assert logged.returncode == 0, logged.stderr[-3000:]
    runs = _runs(cluster["uri"], [_experiment_id(cluster["uri"], experiment)])
    [parent] = [r for r in runs if _tags(r).get("repro.role") == "sweep"]
    kids = [r for r in runs if _tags(r).get("mlflow.parentRunId") == parent["info"]["run_id"]]
    assert parent["info"]["status"] == "FINISHED" and _metrics(parent)["n_ok"] == 2
    assert len(runs) == 3 and {k["info"]["status"] for k in kids} == {"FINISHED"} and len(kids) == 2


def _one_parent_with_four_finished_children(cluster: dict, experiment: str) -> None:
    # resumed in place: the one parent run is reopened and ends with 4 FINISHED children (each
    # job once: a recomputed job's killed run is superseded, a skipped job keeps its run)
    runs = _runs(cluster["uri"], [_experiment_id(cluster["uri"], experiment)])
    parents = [r for r in runs if _tags(r).get("repro.role") == "sweep"]
    assert len(parents) == 1 and parents[0]["info"]["status"] == "FINISHED"
    kids = [r for r in runs if _tags(r).get("mlflow.parentRunId") == parents[0]["info"]["run_id"]]
    assert len(kids) == 4 and {k["info"]["status"] for k in kids} == {"FINISHED"}


def test_cancelled_sweep_resumes_submitting_only_unfinished_jobs(tmp_path, cluster):
    """scancel a 4-job sweep once 2 jobs are done, rerun the command: the finished jobs are not
    submitted again (reused as `skipped`), only the others go to SLURM and complete.

    A job counts as finished once its results are registered, which can be before its job.json
    says "ok" (a task interrupted while logging to MLflow): such a job is reused too. When the
    cancellation left no job unfinished, the scenario is repeated, up to 3 times."""
    for trial in range(3):
        experiment = f"cluster-resume-{uuid.uuid4().hex[:8]}"
        sweep_dir = tmp_path / f"sweep{trial}"
        args = _sweep_args(cluster, experiment, sweep_dir, "seed=21,22,23,24")
        midway = _cancel_midway(tmp_path, cluster, experiment, sweep_dir, args)
        if midway is None:
            continue
        attempt, done_before = midway
        again = run_cli(*args, env=_env(tmp_path, cluster), cwd=tmp_path, timeout=300)
        assert again.returncode == 0, again.stderr[-3000:]
        rows = {int(r["job"]): r for r in _rows(sweep_dir / "summary.csv")}
        skipped = {n for n, r in rows.items() if r["status"] == "skipped"}
        assert done_before <= skipped and {n for n, r in rows.items() if r["status"] == "ok"} == set(range(4)) - skipped
        _one_parent_with_four_finished_children(cluster, experiment)
        attempts = _attempts(sweep_dir)
        if skipped == set(range(4)):  # every job's results were registered: nothing to resubmit
            assert attempts == [attempt]
            continue
        old, new = attempts
        assert old == attempt
        resubmitted = _slurm_ids(new)
        assert len(resubmitted) == 4 - len(skipped)
        assert set(_final_states(resubmitted).values()) == {"COMPLETED"}
        return
    pytest.fail("three cancelled sweeps each left no job unfinished: nothing was resubmitted")


# One writer of the concurrency test: the project's store functions (what every job logs with:
# the race-safe experiment creation, batched logging), started when the go file appears so that
# all 8 create their experiment at the same moment.
_WRITER = """
import os, sys, time
uri, experiment, index, go = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
from repro.app.mlflow_store import experiment_id, get_client
from repro.app.tracking_run import _log_batched
client = get_client(uri)  # import mlflow and connect before the start line
open(f"{go}.ready{index}", "w").close()
while not os.path.exists(go):
    time.sleep(0.005)
run_id = client.create_run(experiment_id(client, uri, experiment), run_name=f"writer {index}").info.run_id
_log_batched(client, run_id, params={"writer": str(index)}, tags={"repro.writer": str(index)})
for step in range(5):
    _log_batched(client, run_id, metrics={f"m{k}": index * 1000 + step * 100 + k for k in range(40)},
                 tags={f"step{step}": "done"})
client.set_terminated(run_id, "FINISHED")
print(run_id)
"""


@pytest.fixture
def fresh_server(cluster):
    """An MLflow server on a new, empty PostgreSQL database (scripts/cluster/cluster.sh
    mlflow-start), stopped and the database dropped afterwards."""
    port = str(int(cluster["REPRO_MLFLOW_PORT"]) + 1)
    db = f"repro_fresh_{os.getpid()}"
    subprocess.run([str(SCRIPT), "mlflow-start", db, port], check=True, capture_output=True, text=True, timeout=180)
    yield f"http://127.0.0.1:{port}"
    subprocess.run([str(SCRIPT), "mlflow-stop", port, db], check=True, capture_output=True, timeout=60)


def test_eight_concurrent_writers_on_a_fresh_store(tmp_path, fresh_server):
    """8 processes start logging at once to a server on an empty database, half of them into
    each of two experiments that do not exist yet: no run, metric or tag is lost, and every
    run is in its own experiment (none in Default)."""
    go = tmp_path / "go"
    names = {i: f"concurrent-{i % 2}" for i in range(8)}
    writers = [subprocess.Popen([sys.executable, "-c", _WRITER, fresh_server, names[i], str(i), str(go)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(8)]
    deadline = time.monotonic() + 120
    while len(list(tmp_path.glob("go.ready*"))) < 8:  # all have imported mlflow and connected
        assert all(w.poll() is None for w in writers), [w.stderr.read()[-2000:] for w in writers if w.poll()]
        assert time.monotonic() < deadline, "writers did not get ready"
        time.sleep(0.05)
    go.touch()
    run_ids = {}
    for i, w in enumerate(writers):
        out, err = w.communicate(timeout=120)
        assert w.returncode == 0, err[-2000:]
        run_ids[i] = out.split()[-1]
    experiments = _rest(fresh_server, "experiments/search", {"max_results": 100})["experiments"]
    by_name = {e["name"]: e["experiment_id"] for e in experiments}
    assert set(by_name) == {"Default", "concurrent-0", "concurrent-1"}
    runs = {r["info"]["run_id"]: r for r in _runs(fresh_server, list(by_name.values()))}
    assert set(runs) == set(run_ids.values())
    for i, run_id in run_ids.items():
        run = runs[run_id]
        assert run["info"]["experiment_id"] == by_name[names[i]], f"writer {i} landed in the wrong experiment"
        assert run["info"]["status"] == "FINISHED"
        assert _tags(run)["repro.writer"] == str(i)
        assert {f"step{s}" for s in range(5)} <= set(_tags(run))
        assert _metrics(run) == {f"m{k}": float(i * 1000 + 400 + k) for k in range(40)}  # latest values
        history = _rest(fresh_server, "metrics/get-history", query={"run_id": run_id, "metric_key": "m7"})
        assert sorted(m["value"] for m in history["metrics"]) == [float(i * 1000 + s * 100 + 7) for s in range(5)]


# --------------------------------------------------------------------------- packing, requeue, lost tasks, dry run

def _wait_submitted(proc: subprocess.Popen, sweep_dir: Path, timeout: float = 180) -> list[str]:
    deadline = time.monotonic() + timeout
    while not (sweep_dir / ".submitit").is_dir() or not _attempts(sweep_dir) or not _slurm_ids(_attempts(sweep_dir)[-1]):
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.monotonic() < deadline, "nothing was submitted"
        time.sleep(0.1)
    return _slurm_ids(_attempts(sweep_dir)[-1])


@pytest.mark.parametrize("signal_name", ["USR2", "TERM"])
def test_signalled_job_is_requeued_and_completes_from_the_cache(tmp_path, cluster, signal_name):
    """A running SLURM task gets submitit's time-limit warning (USR2, what `--signal=USR2@...`
    sends before the limit) or a pre-emption notice (SIGTERM while RUNNING) once its first four
    stages are cached: submitit checkpoints and requeues it (sacct REQUEUED, then COMPLETED) and
    the requeued task finishes the job reading those stages from the cache; only the stage that
    was running (reviewer notes, slow here through its timing repeats) is computed again."""
    experiment = f"cluster-requeue-{uuid.uuid4().hex[:8]}"
    sweep_dir = tmp_path / "sweep"
    # default data: the notes stage takes seconds after the evaluation is cached
    args = ["run", "-m", "hydra/launcher=slurm", "baseline=none", "metrics.timing_repeats=3000", "seed=31",
            f"tracking.uri={cluster['uri']}", f"tracking.experiment_name={experiment}", f"hydra.sweep.dir={sweep_dir}"]
    env = {**os.environ, **_env(tmp_path, cluster)}
    proc = subprocess.Popen([str(Path(sys.executable).with_name("repro")), *args], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    [job_id] = _wait_submitted(proc, sweep_dir)
    deadline = time.monotonic() + 900  # it may wait for a node on a shared cluster
    while not list((tmp_path / "cache" / "evaluation").glob("*/*")):
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.monotonic() < deadline, "the job never cached its evaluation"
        time.sleep(0.05)
    subprocess.run(["scancel", f"--signal={signal_name}", job_id], check=True)
    _, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]

    record = json.loads((sweep_dir / "0" / "job.json").read_text())
    assert record["status"] == "ok"
    assert record["slurm"] == {"job_id": job_id, "restart_count": 1}, "the signal came too late (job already done?)"
    assert record["cache"] == {"data": True, "features": True, "model": True, "evaluation": True, "notes": False}
    history = subprocess.run(["sacct", "-n", "-X", "-D", "-P", "-j", job_id, "-o", "State"],
                             capture_output=True, text=True, check=True).stdout.split()
    assert history[0] == "REQUEUED" and history[-1] == "COMPLETED", history
    log_text = "\n".join(p.read_text() for p in _attempts(sweep_dir)[0].glob(f"{job_id}/*_log.out"))
    assert f"Requeued job {job_id}" in log_text
    [row] = _rows(sweep_dir / "summary.csv")
    assert row["status"] == "ok"
    # one child, FINISHED: the interrupted first run was not logged (its record is rewritten)
    runs = _runs(cluster["uri"], [_experiment_id(cluster["uri"], experiment)])
    [parent] = [r for r in runs if _tags(r).get("repro.role") == "sweep"]
    [child] = [r for r in runs if r is not parent]
    assert _tags(child)["mlflow.parentRunId"] == parent["info"]["run_id"] and child["info"]["status"] == "FINISHED"
    assert child["info"]["run_id"] == row["mlflow_run_id"]


def test_packed_jobs_in_arrays_split_at_the_array_limit(tmp_path, cluster):
    """5 jobs, 2 per SLURM task, at most 2 tasks per array: 3 tasks in 2 arrays; each job has
    its own run directory, job.json (naming the task that ran it) and MLflow child."""
    experiment = f"cluster-pack-{uuid.uuid4().hex[:8]}"
    sweep_dir = tmp_path / "sweep"
    proc = run_cli(*_sweep_args(cluster, experiment, sweep_dir, "seed=41,42,43,44,45",
                                "hydra.launcher.jobs_per_task=2", "hydra.launcher.max_array_size=2"),
                   env=_env(tmp_path, cluster), cwd=tmp_path, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    [attempt] = _attempts(sweep_dir)
    ids = _slurm_ids(attempt)
    assert len(ids) == 3 and len({i.split("_")[0] for i in ids}) == 2, ids
    assert set(_final_states(ids).values()) == {"COMPLETED"}
    records = {n: json.loads((sweep_dir / str(n) / "job.json").read_text()) for n in range(5)}
    assert {r["status"] for r in records.values()} == {"ok"}
    tasks = [records[n]["slurm"]["job_id"] for n in range(5)]
    assert set(tasks) == set(ids) and sorted(tasks.count(i) for i in ids) == [1, 2, 2]
    runs = _runs(cluster["uri"], [_experiment_id(cluster["uri"], experiment)])
    [parent] = [r for r in runs if _tags(r).get("repro.role") == "sweep"]
    kids = [r for r in runs if _tags(r).get("mlflow.parentRunId") == parent["info"]["run_id"]]
    assert len(kids) == 5 and {k["info"]["status"] for k in kids} == {"FINISHED"}
    assert {r["mlflow_run_id"] for r in _rows(sweep_dir / "summary.csv")} == {k["info"]["run_id"] for k in kids}


def test_task_that_never_ran_is_recorded_failed_and_resubmitted(tmp_path, cluster):
    """The tasks' batch script fails before the job starts (a setup line exits 3): no
    traceback, exit 1, summary.csv names each job's SLURM task and state; the same command
    without the broken setup submits both jobs again and they complete."""
    sweep_dir = tmp_path / "sweep"
    args = ["run", "-m", "hydra/launcher=slurm", *FAST, "seed=51,52", "tracking=none", f"hydra.sweep.dir={sweep_dir}"]
    broken = run_cli(*args, 'hydra.launcher.setup=["exit 3"]', env=_env(tmp_path, cluster), cwd=tmp_path, timeout=900)
    assert broken.returncode == 1, broken.stderr[-3000:]
    assert "Traceback" not in broken.stderr and "2 of 2 jobs did not succeed" in broken.stderr
    [first] = _attempts(sweep_dir)
    ids = _slurm_ids(first)
    rows = _rows(sweep_dir / "summary.csv")
    assert [r["status"] for r in rows] == ["failed", "failed"]
    for row, task in zip(rows, ids):
        assert f"SLURM task {task} ended FAILED without a result" in row["error"], row["error"]
    again = run_cli(*args, env=_env(tmp_path, cluster), cwd=tmp_path, timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    assert [r["status"] for r in _rows(sweep_dir / "summary.csv")] == ["ok", "ok"]
    old, new = _attempts(sweep_dir)
    assert old == first and len(_slurm_ids(new)) == 2


def test_dry_run_prints_the_sbatch_script_and_submits_nothing(tmp_path):
    """`hydra.launcher.dry_run=true` with the slurm_array preset: the sbatch script of the one
    array (3 jobs, 2 per task: 2 tasks) with the preset's resources, exit 0, nothing submitted."""
    sweep_dir = tmp_path / "sweep"
    proc = run_cli("run", "-m", "hydra/launcher=slurm_array", *FAST, "seed=61,62,63", "tracking=none",
                   "hydra.launcher.jobs_per_task=2", "hydra.launcher.dry_run=true", f"hydra.sweep.dir={sweep_dir}",
                   env={"REPRO_CACHE_DIR": str(tmp_path / "cache")}, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    assert "# dry run: sbatch script 1 of 1: 2 SLURM task(s), jobs 0-2 (3), nothing submitted" in out
    for line in ("#SBATCH --array=0-1%2", "#SBATCH --mem=4GB", "#SBATCH --time=120", "#SBATCH --cpus-per-task=1",
                 "#SBATCH --signal=USR2@120", "-m submitit.core._submit"):
        assert line in out, out
    submitted = list((sweep_dir / ".submitit").glob("*/*/*_submitted.pkl")) if (sweep_dir / ".submitit").is_dir() else []
    assert submitted == []
    assert not any((sweep_dir / str(n) / "job.json").exists() for n in range(3))
