"""The SLURM launcher's packing, array splitting and checkpoint, without a cluster
(tests/test_cluster.py runs them through sbatch)."""
from __future__ import annotations

import subprocess

import pytest

from repro.app import launcher
from repro.app.launcher import DEFAULT_MAX_ARRAY_SIZE, PackedJobs, ResumingSlurmLauncher, max_array_size


class _Jobs:
    """Stands in for the launcher's per-job call: records which jobs ran; job 2 is 'pre-empted'."""

    def __init__(self, interrupt_at: int | None = None) -> None:
        self.ran: list[int] = []
        self.interrupt_at = interrupt_at

    def __call__(self, overrides, job_dir_key, idx, job_id, state):
        if idx == self.interrupt_at:
            self.interrupt_at = None
            raise KeyboardInterrupt("signal")
        self.ran.append(idx)
        return f"return {idx}"


def test_packed_jobs_checkpoint_keeps_finished_jobs():
    """A pack interrupted in its third job is checkpointed: the requeued pack runs only the
    interrupted job and the ones after it, and returns every job's result in order."""
    jobs = _Jobs(interrupt_at=2)
    pack = [(n, [f"seed={n}"]) for n in range(4)]
    packed = PackedJobs(jobs, state=None)
    with pytest.raises(KeyboardInterrupt):
        packed(pack)
    assert jobs.ran == [0, 1]
    requeued = packed.checkpoint(pack)  # what submitit's handler dumps for the requeued task
    assert requeued.result() == ["return 0", "return 1", "return 2", "return 3"]
    assert jobs.ran == [0, 1, 2, 3]


def test_arrays_split_at_the_limit(monkeypatch):
    fake = ResumingSlurmLauncher.__new__(ResumingSlurmLauncher)
    fake.params = {"max_array_size": 3}
    assert [len(a) for a in fake._arrays(list(range(7)))] == [3, 3, 1]
    fake.params = {"max_array_size": None}
    monkeypatch.setattr(launcher, "max_array_size", lambda: 1001)
    assert [len(a) for a in fake._arrays(list(range(1002)))] == [1001, 1]


def test_max_array_size_from_scontrol(monkeypatch):
    def run(cmd, **kwargs):
        return subprocess.CompletedProcess(cmd, 0, stdout="MaxArraySize            = 40\nMaxJobCount = 10000\n")

    monkeypatch.setattr(subprocess, "run", run)
    assert max_array_size() == 40

    def missing(cmd, **kwargs):
        raise FileNotFoundError("scontrol")

    monkeypatch.setattr(subprocess, "run", missing)
    assert max_array_size() == DEFAULT_MAX_ARRAY_SIZE
