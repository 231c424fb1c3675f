"""Pre-emption and time limits of a job running as a SLURM task under submitit.

submitit installs, in the task's process, a handler for its warning signal (``USR2``, which
``sbatch --signal=USR2@<signal_delay_s>`` sends that many seconds before the time limit): it
asks the submitted callable for a checkpoint, requeues the task (``scontrol requeue``) and
exits. The requeued task runs the callable again; a job's finished stages are in the stage
cache, so it continues from there. :func:`requeue_handler` gives the job code that handler,
and :func:`job_running` tells a pre-emption notice (SIGTERM while the job still runs) from a
``scancel`` (the job is already ending): ``scontrol requeue`` would requeue a cancelled job.
"""
from __future__ import annotations

import os
import signal
import subprocess
from typing import Any, Callable

__all__ = ["job_running", "requeue_handler"]


def requeue_handler() -> tuple[int, Callable[..., Any]] | None:
    """(submitit's warning signal, its checkpoint-and-requeue handler) in a SLURM task run by
    submitit; None in any other process."""
    if not os.environ.get("SUBMITIT_FOLDER") or not os.environ.get("SLURM_JOB_ID"):
        return None
    from submitit.core.job_environment import JobEnvironment, SignalHandler

    sig = JobEnvironment._usr_sig()
    handler = signal.getsignal(sig)
    if isinstance(getattr(handler, "__self__", None), SignalHandler):
        return sig, handler
    return None


def job_running() -> bool:
    """Whether SLURM still holds this task RUNNING (a cancelled or timed-out one is COMPLETING)."""
    try:
        out = subprocess.run(["scontrol", "show", "job", "-o", os.environ["SLURM_JOB_ID"]],
                             capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError, KeyError):
        return False
    return " JobState=RUNNING " in f" {out} "
