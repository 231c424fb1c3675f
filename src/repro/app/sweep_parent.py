"""A sweep's parent MLflow run, as its tracking worker opens and closes it.

The sweep's process (:class:`repro.app.sweep.SweepCallback`) decides what the parent run is --
its label, params and tags, at the end its metrics, artefacts and status -- and sends that to
its tracking worker (:mod:`repro.app.tracking_worker`, requests ``sweep_open`` /
``sweep_close``), which does the MLflow work here. So the sweep's process never imports mlflow
(~1.4 s, plus ~0.5 s of interpreter teardown with SQLAlchemy loaded), and the import happens
on the other core while Hydra composes the sweep.

Opening reaps the runs of killed processes, then finds an earlier parent by ``repro.sweep_key``:
the same sweep resumed in the same directory (``repro.sweep_dir``) reopens it -- one parent
run whose children the reused jobs already are -- otherwise a new parent is started (tagged
``repro.resumes`` with an unfinished earlier one of the same command in another directory).
The parent is owned (``repro.pid``) by the sweep's process, not by the worker, so a later
sweep reaps it if that process dies.
"""
from __future__ import annotations

from repro.app.mlflow_store import experiment_id, get_client, reap_stale_runs
from repro.app.tracking import RunTracker

__all__ = ["close_parent", "open_parent"]


def open_parent(msg: dict) -> tuple[RunTracker, dict]:
    """Reap, then reopen or start the parent run described by a ``sweep_open`` request.

    Returns
    -------
    (RunTracker, dict)
        The open parent, and the reply: ``run_id``, ``name``, ``experiment_id``, ``reaped``
        (how many runs of killed processes were marked KILLED), ``resumed`` (reopened).
    """
    uri, wal = msg["uri"], msg.get("sqlite_wal", True)
    client = get_client(uri, sqlite_wal=wal)
    exp_id = experiment_id(client, uri, msg["experiment"])
    reaped = reap_stale_runs(client, exp_id)
    previous = client.search_runs(
        [exp_id], filter_string=f"tags.`repro.sweep_key` = '{msg['sweep_key']}'",
        order_by=["attributes.start_time DESC"], max_results=1,
    )
    parent = RunTracker(uri, msg["experiment"], msg["label"], sqlite_wal=wal, owner_pid=msg["owner_pid"])
    tags = dict(msg.get("tags", {}))
    resumed = bool(len(previous)) and previous[0].data.tags.get("repro.sweep_dir") == msg["sweep_dir"]
    if resumed:
        parent.reopen(previous[0].info.run_id, tags)
    else:
        if len(previous) and previous[0].info.status != "FINISHED":
            tags["repro.resumes"] = previous[0].info.run_id  # same command, another directory
        parent.start(msg.get("params", {}), tags)
    return parent, {"run_id": parent.run_id, "name": parent.name, "experiment_id": exp_id,
                    "reaped": len(reaped), "resumed": resumed}


def close_parent(parent: RunTracker | None, msg: dict) -> None:
    """Log the ``sweep_close`` request's metrics and artefacts to the parent and end it with
    its status (also when logging failed: the status matters more; the failure is raised).

    ``parent`` is the run this worker opened, if it is the request's ``run_id``; else (a worker
    restarted after the first one died) the run is addressed by its id.
    """
    if parent is None or parent.run_id != msg["run_id"]:
        parent = RunTracker(msg["uri"], msg["experiment"], "")
        parent.run_id = msg["run_id"]
    try:
        if msg.get("reap"):  # workers killed before they could end their runs: KILLED now
            client = get_client(msg["uri"])
            reap_stale_runs(client, experiment_id(client, msg["uri"], msg["experiment"]))
        parent.log_metrics(msg.get("metrics", {}))
        client = get_client(msg["uri"])
        for path in msg.get("artifacts", []):
            client.log_artifact(parent.run_id, path)
    finally:
        error = msg.get("error")
        parent.end_described(msg["status"], tuple(error) if error else None)
