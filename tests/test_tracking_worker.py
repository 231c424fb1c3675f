"""The tracking worker (repro.app.tracking_worker / tracking_client): runs end honestly even
when the run process dies, and a returned `repro run` has its run complete in MLflow."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import SMALL, run_cli

# A run process that opens a run through its worker, says so, then hangs until killed.
_OPEN_AND_HANG = """
import sys, time
from repro.app.tracking_client import RemoteTracker
t = RemoteTracker(sys.argv[1], "repro", "doomed").start({"a": "1"}, {"repro.t": "x"})
t.log_metrics({"m": 1.5})
print(t.run_id, flush=True)
time.sleep(600)
"""


def _client(env):
    from mlflow import MlflowClient

    return MlflowClient(tracking_uri=env["MLFLOW_TRACKING_URI"])


def _status_within(client, run_id, seconds):
    deadline = time.time() + seconds
    while True:
        status = client.get_run(run_id).info.status
        if status != "RUNNING" or time.time() > deadline:
            return status
        time.sleep(0.1)


def test_a_sigkilled_run_process_leaves_its_run_killed_not_running(tracking_env):
    proc = subprocess.Popen([sys.executable, "-c", _OPEN_AND_HANG, tracking_env["MLFLOW_TRACKING_URI"]],
                            stdout=subprocess.PIPE, text=True, env={**os.environ, **tracking_env})
    run_id = proc.stdout.readline().strip()
    assert run_id, "the run process did not open its run"
    client = _client(tracking_env)
    assert client.get_run(run_id).info.status == "RUNNING"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # no later run reaps it: the worker, seeing its pipe close, ends the run itself
    assert _status_within(client, run_id, 60) == "KILLED"
    run = client.get_run(run_id)
    assert "killed" in run.data.tags["repro.error"]
    assert run.data.tags["repro.pid"] == str(proc.pid), "owned by the run process, not by the worker"
    assert run.data.params == {"a": "1"}


def test_a_failed_queued_call_keeps_the_run_from_finishing(tmp_path, tracking_env):
    from repro.app.tracking_client import RemoteTracker, TrackingWorkerError

    t = RemoteTracker(tracking_env["MLFLOW_TRACKING_URI"], "repro", "bad").start({}, {})
    t.supersede("0" * 32)  # unknown run: logged by the worker, not an error
    t.log_metrics({"bad!name": 1.0})  # MLflow refuses the key
    with pytest.raises(TrackingWorkerError):
        t.end("FINISHED")
    t.end("FAILED", "logging failed")
    run = _client(tracking_env).get_run(t.run_id)
    assert run.info.status == "FAILED" and run.data.tags["repro.error"] == "logging failed"


def test_returned_repro_run_has_its_run_complete(tmp_path, tracking_env):
    out = tmp_path / "r"
    res = run_cli("run", *SMALL, "notes.enabled=false", f"hydra.run.dir={out}", env=tracking_env)
    assert res.returncode == 0, res.stderr[-2000:]
    job = json.loads((out / "job.json").read_text())
    results = json.loads((out / "results.json").read_text())
    client = _client(tracking_env)
    run = client.get_run(job["mlflow_run_id"])  # read at once: no waiting for a worker
    assert run.info.status == "FINISHED"
    assert run.data.params["model.covariance_type"] == "full" and run.data.params["data.synth.n_frames"] == "60"
    scalars = {k: v for k, v in results["metrics"].items()
               if isinstance(v, (int, float)) and not isinstance(v, bool)}
    assert scalars and all(run.data.metrics[k] == pytest.approx(float(v), rel=1e-12) for k, v in scalars.items())
    assert run.data.tags["repro.dataset_sha256"] == results["dataset_sha256"]
    assert run.data.tags["repro.pid"] != "", run.data.tags
    names = {f.path for f in client.list_artifacts(run.info.run_id)}
    assert {"config.yaml", "results.json", "features.csv", "claims.md", "model.json"} <= names
    assert [i.dataset.digest for i in run.inputs.dataset_inputs] == [results["dataset_sha256"][:36]]


def test_a_sweeps_jobs_log_through_its_worker_and_a_killed_job_ends_killed(tracking_env):
    """Under a sweep's tracking worker (listening on its socket) a job process starts no worker
    of its own; when it is SIGKILLed the worker ends its run KILLED; once the sweep lets the
    worker go, the socket is gone and the worker exits."""
    from repro.app import tracking_client, tracking_service

    worker = tracking_client.sweep_worker()
    assert worker.listening()
    try:
        probe = _OPEN_AND_HANG.replace("print(t.run_id, flush=True)",
                                       "import repro.app.tracking_client as c\n"
                                       "print(t.run_id, c._channel.proc is None, flush=True)")
        proc = subprocess.Popen([sys.executable, "-c", probe, tracking_env["MLFLOW_TRACKING_URI"]],
                                stdout=subprocess.PIPE, text=True,
                                env={**os.environ, **tracking_env, tracking_service.SOCKET_ENV: worker.socket_path})
        run_id, no_worker = proc.stdout.readline().split()
        assert no_worker == "True", "the job started a tracking worker instead of using the sweep's"
        client = _client(tracking_env)
        assert client.get_run(run_id).info.status == "RUNNING"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert _status_within(client, run_id, 60) == "KILLED"
        assert client.get_run(run_id).data.tags["repro.pid"] == str(proc.pid)
    finally:
        os.environ[tracking_service.SOCKET_ENV] = worker.socket_path  # as a sweep names it
        tracking_client.stop_sweep_worker()
    assert not os.path.exists(worker.socket_path) and tracking_service.SOCKET_ENV not in os.environ
    assert worker.proc.wait(timeout=30) == 0


def test_a_sweeps_parent_run_ends_killed_when_the_sweep_process_dies(tracking_env):
    """The sweep's process opens its parent through its worker, then is SIGKILLed: the worker
    (its own session, so it survives) ends the parent KILLED, owned by the sweep's process."""
    code = """
import os, sys, time
from repro.app import tracking_client
reply = tracking_client.sweep_worker().call(
    "sweep_open", uri=sys.argv[1], experiment="repro", label="sweep doomed", sweep_key="k1", sweep_dir="/nowhere",
    owner_pid=os.getpid(), params={"seed": "0,1"}, tags={"repro.role": "sweep", "repro.sweep_key": "k1",
                                                          "repro.sweep_dir": "/nowhere"})
print(reply["run_id"], reply["resumed"], flush=True)
time.sleep(600)
"""
    proc = subprocess.Popen([sys.executable, "-c", code, tracking_env["MLFLOW_TRACKING_URI"]],
                            stdout=subprocess.PIPE, text=True, env={**os.environ, **tracking_env})
    run_id, resumed = proc.stdout.readline().split()
    assert resumed == "False"
    client = _client(tracking_env)
    run = client.get_run(run_id)
    assert run.info.status == "RUNNING" and run.data.params == {"seed": "0,1"}
    assert run.data.tags["repro.pid"] == str(proc.pid), "owned by the sweep's process, not by its worker"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert _status_within(client, run_id, 60) == "KILLED"
    assert "sweep's process ended" in client.get_run(run_id).data.tags["repro.error"]
