"""MLflow for the commands that are not a pipeline run: ``repro robot``'s run, open while it
works (:func:`tracked_command`), and a report's files attached to the run it describes
(:func:`attach_report`). mlflow is imported only inside these functions."""
from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Mapping

from repro.errors import ConfigError
from repro.app.mlflow_store import get_client, resolve_uri
from repro.app.run_record import MAX_VALUE
from repro.app.tracking_run import _SKIPPED_FILES, _client, _log_batched, _upload, describe_tracking_error, metric_values, \
    settings_record

__all__ = ["attach_report", "describe_error", "tracked_command"]

log = logging.getLogger("repro.app.tracking")

def describe_error(error: BaseException | str) -> tuple[str, str]:
    """(one-line summary, full text with traceback) of a run's error."""
    import traceback

    if isinstance(error, str):
        return error, error
    text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
    return f"{type(error).__name__}: {error}", text


def attach_report(run: Mapping[str, str], files: Iterable[str | os.PathLike], *, artifact_path: str = "report") -> None:
    """Log report files as artefacts (under ``report/``) of an existing run.

    ``run`` is the record the report found (``run_id``, ``tracking_uri``: a job's ``job.json``
    or a sweep's ``sweep.json``); a :class:`ConfigError` names the store if it is unreachable.
    """
    uri = run.get("tracking_uri") or resolve_uri(None)
    try:
        client = get_client(uri)
        for path in files:
            client.log_artifact(run["run_id"], str(path), artifact_path=artifact_path)
    except ConfigError:
        raise
    except Exception as exc:
        raise ConfigError(f"tracking: cannot attach the report to MLflow run {run['run_id']} at {uri}: "
                          f"{describe_tracking_error(exc, uri)}") from exc


class _CommandRun:
    """The MLflow run of a non-pipeline command (``repro robot``), open while it runs."""

    def __init__(self, client, run_id: str, name: str, uri: str):
        self.client, self.run_id, self.name, self.uri = client, run_id, name, uri

    def log_metrics(self, metrics: Mapping[str, Any]) -> None:
        _log_batched(self.client, self.run_id, metrics=metric_values(metrics))


@contextmanager
def tracked_command(cfg, *, label: str, params: Mapping[str, str], tags: Mapping[str, str],
                    out_dir: str | os.PathLike):
    """One MLflow run around a non-pipeline command (``repro robot``), ended honestly: FINISHED
    after ``out_dir``'s files are logged, FAILED with the error, KILLED on Ctrl-C. ``cfg`` is a
    :class:`TrackingConfig`; disabled, nothing is logged and ``None`` is yielded."""
    if not cfg.enabled:
        yield None
        return
    settings = settings_record(cfg)
    client, exp_id = _client(settings)
    run = client.create_run(exp_id, run_name=cfg.run_name or label)
    tracker = _CommandRun(client, run.info.run_id, f"{cfg.run_name or label}-{run.info.run_id[:12]}", settings["uri"])
    _log_batched(client, tracker.run_id, params=params, tags={**tags, "mlflow.runName": tracker.name})
    try:
        yield tracker
    except BaseException as exc:
        status = "KILLED" if isinstance(exc, KeyboardInterrupt) else "FAILED"
        try:
            client.set_tag(tracker.run_id, "repro.error", describe_error(exc)[0][:MAX_VALUE] or "error")
            client.set_terminated(tracker.run_id, status=status)
        except Exception as end_exc:  # the command's own error is the one to see
            log.warning("could not end MLflow run %s as %s: %s", tracker.run_id, status, end_exc)
        raise
    if cfg.log_artifacts:
        _upload(client, tracker.run_id, Path(out_dir), exclude=_SKIPPED_FILES, already=set())
    client.set_terminated(tracker.run_id, status="FINISHED")
