"""The SLURM launcher of ``repro run -m hydra/launcher=slurm`` (conf/hydra/launcher/slurm.yaml).

Hydra's submitit SLURM launcher submits every job of a sweep. Rerunning a cancelled sweep
would then queue (and wait for a node for) jobs whose results already exist, only for each to
find them and copy them (status ``skipped``). This launcher asks the resume index first
(:func:`repro.app.sweep_resume.finished_jobs`: the job's run key -> ``<cache dir>/run/``, the
same lookup the job does, keys derived without composing every job) and
submits only the jobs without a registered result; the finished ones are reused in the
sweep's own process, through the ordinary job code, so summary.csv and MLflow record them as
``skipped`` exactly as in a local resume. (A registered result whose files no longer check
out is recomputed by that in-process job: correct, only not on the cluster.)
"""
from __future__ import annotations

import logging
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

from hydra.core.config_store import ConfigStore
from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, filter_overrides, run_job
from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf, SlurmQueueConf
from hydra_plugins.hydra_submitit_launcher.submitit_launcher import SlurmLauncher
from omegaconf import OmegaConf, open_dict

from repro.app.sweep_resume import finished_jobs

__all__ = ["DEFAULT_MAX_ARRAY_SIZE", "ResumingSlurmConf", "ResumingSlurmLauncher", "max_array_size"]

log = logging.getLogger("repro.app.launcher")

# SLURM's own default MaxArraySize: the array limit assumed when `scontrol show config` cannot say.
DEFAULT_MAX_ARRAY_SIZE = 1001


@dataclass
class ResumingSlurmConf(SlurmQueueConf):
    """``hydra/launcher=slurm``: Hydra's submitit SLURM settings, the project's defaults, and
    the settings only this launcher has (docs/cluster.md)."""

    _target_: str = "hydra_plugins.repro_launcher.ResumingSlurmLauncher"
    timeout_min: int = 30
    cpus_per_task: Optional[int] = 1
    # --mem per task; 2 GB holds the default data with numpy/sklearn/mlflow loaded (a partition
    # without DefMemPerNode otherwise grants a task the whole node)
    mem_gb: Optional[int] = 2
    # requeues of a task that got submitit's time-limit warning (USR2, signal_delay_s before the
    # limit); a pre-empted task (SIGTERM while running) is requeued without using one
    max_num_timeout: int = 3
    # sweep jobs run one after another in one SLURM task (each its own run directory,
    # job.json and MLflow child): start-up paid once per task
    jobs_per_task: int = 1
    # tasks per sbatch array; None: the cluster's MaxArraySize (`scontrol show config`)
    max_array_size: Optional[int] = None
    # print the sbatch script(s) and submit nothing
    dry_run: bool = False


ConfigStore.instance().store(group="hydra/launcher", name="repro_slurm", node=ResumingSlurmConf, provider="repro")

# settings of this launcher, not of submitit's executor
_OWN_KEYS = ("jobs_per_task", "max_array_size", "dry_run")


class ResumingSlurmLauncher(SlurmLauncher):
    """Submitit SLURM launcher that submits only the jobs a resumed sweep still lacks.

    Takes the parameters of Hydra's ``submitit_slurm`` launcher (partition, timeout_min,
    cpus_per_task, mem_gb, array_parallelism, ...).
    """

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        numbered = list(enumerate((list(o) for o in job_overrides), start=initial_job_idx))
        hits = finished_jobs(self.config, [o for _, o in numbered], config_loader=self.hydra_context.config_loader)
        done = [job for job, hit in zip(numbered, hits) if hit]
        done_idx = {idx for idx, _ in done}
        todo = [(idx, o) for idx, o in numbered if idx not in done_idx]
        log.info("resume: %d of %d jobs already have results and are not submitted; submitting %d",
                 len(done), len(numbered), len(todo))
        per_task = int(self.params.get("jobs_per_task") or 1)
        if per_task < 1:
            raise ValueError(f"hydra.launcher.jobs_per_task: expected an integer >= 1, got {per_task}")
        packs = [todo[i:i + per_task] for i in range(0, len(todo), per_task)]
        if self.params.get("dry_run"):
            self._dry_run(packs)
            raise SystemExit(0)
        # Submit first (sbatch returns at once), then reuse the finished jobs while they queue.
        jobs = self._submit(packs) if packs else []
        returns = {idx: self._run_here(idx, o) for idx, o in done}
        for pack, job in zip(packs, jobs):
            try:
                returns.update((idx, ret) for (idx, _), ret in zip(pack, job.results()[0]))
            except _uncompleted():
                returns.update((idx, self._lost(idx, o, job)) for idx, o in pack)
        return [returns[idx] for idx, _ in numbered]

    # ------------------------------------------------------------------ running them

    def _run_here(self, idx: int, overrides: list[str]) -> JobReturn:
        """A finished job through the ordinary job code in this process (it reuses the result)."""
        config = self.hydra_context.config_loader.load_sweep_config(self.config, overrides)
        with open_dict(config.hydra.job):
            config.hydra.job.id = f"reused_{idx}"
            config.hydra.job.num = idx
        return run_job(hydra_context=self.hydra_context, task_function=self.task_function, config=config,
                       job_dir_key="hydra.sweep.dir", job_subdir_key="hydra.sweep.subdir")

    def _executor(self) -> Any:
        """submitit's SLURM executor with this launcher's parameters, as the parent class builds it."""
        import submitit

        init_keys = {"submitit_folder", "max_num_timeout", *_OWN_KEYS}
        executor = submitit.AutoExecutor(cluster=self._EXECUTOR, folder=self.params["submitit_folder"],
                                         slurm_max_num_timeout=self.params["max_num_timeout"])
        base = set(OmegaConf.structured(BaseQueueConf).keys())
        executor.update_parameters(**{k if k in base else f"{self._EXECUTOR}_{k}": v
                                      for k, v in self.params.items() if k not in init_keys})
        # Submitted held: submitit makes each task's log folder only after sbatch returns, and an
        # idle node can start a task before that; SLURM cannot open the task's stdout there and
        # the task FAILS without having run. Released once the folders exist.
        extra = dict(self.params.get("additional_parameters") or {})
        executor.update_parameters(slurm_additional_parameters={**extra, "hold": True})
        return executor

    def _arrays(self, packs: list) -> list[list]:
        """The packs in arrays of at most the cluster's (or ``max_array_size``) tasks each."""
        size = self.params.get("max_array_size") or max_array_size()
        return [packs[i:i + size] for i in range(0, len(packs), size)]

    def _submit(self, packs: list[list[tuple[int, list[str]]]]) -> list[Any]:
        """SLURM job arrays of the given packs of (job number, overrides), one task per pack,
        each job keeping its own number."""
        executor = self._executor()
        state = Singleton.get_state()
        for pack in packs:
            for idx, overrides in pack:
                log.info("\t#%d : %s", idx, " ".join(filter_overrides(overrides)))
        run = PackedJobs(self, state)
        jobs: list[Any] = []
        for array in self._arrays(packs):
            submitted = executor.map_array(run, array)
            _release(sorted({job.job_id.split("_")[0] for job in submitted}))
            jobs += submitted
        log.info("submitted %d jobs as %d SLURM tasks in %d array(s)", sum(map(len, packs)), len(jobs),
                 len({j.job_id.split("_")[0] for j in jobs}))
        return jobs

    def _dry_run(self, packs: list[list[tuple[int, list[str]]]]) -> None:
        """Print the sbatch script of every array :meth:`_submit` would submit; submit nothing."""
        from submitit.slurm.slurm import _make_sbatch_string

        slurm = self._executor()._executor
        arrays = self._arrays(packs)
        for n, array in enumerate(arrays, start=1):
            jobs = [idx for pack in array for idx, _ in pack]
            print(f"# dry run: sbatch script {n} of {len(arrays)}: {len(array)} SLURM task(s), "
                  f"jobs {jobs[0]}-{jobs[-1]} ({len(jobs)}), nothing submitted")
            params = {**slurm.parameters, **({"map_count": len(array)} if len(array) > 1 else {})}
            print(_make_sbatch_string(command=slurm._submitit_command_str, folder=slurm.folder, **params))
        if not arrays:
            print("# dry run: every job has a result; nothing would be submitted")

    def _lost(self, idx: int, overrides: list[str], job: Any) -> JobReturn:
        """A job whose SLURM task ended without a result (FAILED / NODE_FAIL before it ran, or
        killed): its own record if the task wrote a final one, else a failed ``job.json``
        naming the task and its SLURM state. The job returns normally, so the sweep goes on
        and counts it; a rerun submits it again (it has no registered result)."""
        from repro.app.job_record import fail, new_record, read_json, write_json
        from repro.run.manifest import JOB_FILE, SWEEP_FILE

        config = self.hydra_context.config_loader.load_sweep_config(self.config, overrides)
        with open_dict(config.hydra.job):
            config.hydra.job.id = str(job.job_id)
            config.hydra.job.num = idx
        out_dir = Path(str(config.hydra.sweep.dir)) / str(config.hydra.sweep.subdir)
        record = read_json(out_dir / JOB_FILE) or {}
        ran = (record.get("slurm") or {}).get("job_id") == str(job.job_id) and record.get("status") != "running"
        if not ran:
            from repro.run.experiment import run_key

            state = _state(job)
            out_dir.mkdir(parents=True, exist_ok=True)
            sweep = read_json(Path(str(config.hydra.sweep.dir)) / SWEEP_FILE) or {}
            swept = sweep.get("tracking") or {}
            job_config = config.copy()
            with open_dict(job_config):
                del job_config["hydra"]
            # the job's own run key: its rerun resumes this record in place (same MLflow run)
            key = run_key(OmegaConf.to_object(job_config))
            record = new_record(key, overrides, idx, sweep, out_dir, time.time(),
                                record_id=record.get("record_id") if record.get("run_key") == key else None,
                                tracking={**swept, "status": "pending"} if swept.get("uri") else None)
            record["slurm"] = {"job_id": str(job.job_id), "state": state}
            record = fail(record, out_dir, LostTask(f"SLURM task {job.job_id} ended {state} without a result for "
                                                    f"this job (its log: {job.paths.stdout})"), time.time())
            if state.startswith("CANCELLED"):  # scancel'd before it ran: killed, as a running job would be
                record["status"] = "killed"
                write_json(record, out_dir / JOB_FILE)
            log.error("job %d: SLURM task %s ended %s without a result; recorded failed in %s",
                      idx, job.job_id, state, out_dir / JOB_FILE)
        return JobReturn(overrides=overrides, cfg=config, hydra_cfg=config, working_dir=str(out_dir),
                         task_name=str(config.hydra.job.name), status=JobStatus.COMPLETED,
                         _return_value={"status": record.get("status"), "metrics": record.get("metrics") or {},
                                        "run_key": record.get("run_key"), "mlflow_run_id": record.get("mlflow_run_id")})


class LostTask(RuntimeError):
    """A SLURM task ended without running (or finishing) its job."""


class PackedJobs:
    """The callable of one SLURM task: its pack of sweep jobs, run one after another through
    the launcher's job code. Checkpointable (submitit requeues a pre-empted or timed-out task
    with :meth:`checkpoint`'s result): the jobs already finished keep their returns and are
    not run again; the interrupted one reruns, its finished stages from the stage cache."""

    def __init__(self, launcher: "ResumingSlurmLauncher", state: Any) -> None:
        self.launcher, self.state = launcher, state
        self._done: dict[int, JobReturn] = {}

    def __call__(self, pack: list[tuple[int, list[str]]], done: dict | None = None) -> list[JobReturn]:
        self._done = dict(done or {})
        for idx, overrides in pack:
            if idx not in self._done:
                self._done[idx] = self.launcher(list(overrides), "hydra.sweep.dir", idx, f"job_id_for_{idx}", self.state)
        return [self._done[idx] for idx, _ in pack]

    def checkpoint(self, pack: list[tuple[int, list[str]]], done: dict | None = None) -> Any:
        import submitit

        return submitit.helpers.DelayedSubmission(self, pack, dict(self._done))


def _uncompleted() -> type:
    from submitit.core.utils import UncompletedJobError

    return UncompletedJobError


def _state(job: Any) -> str:
    """The SLURM state of a submitit job, from sacct (submitit's own view if sacct says nothing)."""
    proc = subprocess.run(["sacct", "-n", "-X", "-P", "-j", str(job.job_id), "-o", "State"],
                          capture_output=True, text=True)
    # one line per run of the task (a requeued one has several); "CANCELLED by 0" -> CANCELLED
    states = [line.split()[0] for line in proc.stdout.splitlines() if line.strip()] if proc.returncode == 0 else []
    return states[-1] if states else str(job.state)


def max_array_size() -> int:
    """Tasks one sbatch array may hold on this cluster (``MaxArraySize`` of ``scontrol show
    config``; :data:`DEFAULT_MAX_ARRAY_SIZE` when it cannot be read)."""
    try:
        out = subprocess.run(["scontrol", "show", "config"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return DEFAULT_MAX_ARRAY_SIZE
    for line in out.splitlines():
        key, _, value = line.partition("=")
        if key.strip() == "MaxArraySize" and value.strip().isdigit():
            return max(1, int(value.strip()))
    return DEFAULT_MAX_ARRAY_SIZE


def _release(array_ids: list[str]) -> None:
    """Let held SLURM arrays start; if they cannot be released, cancel them (never leave held jobs)."""
    proc = subprocess.run(["scontrol", "release", ",".join(array_ids)], capture_output=True, text=True)
    if proc.returncode != 0:
        subprocess.run(["scancel", *array_ids], capture_output=True)
        raise RuntimeError(f"scontrol release {','.join(array_ids)} failed ({proc.stderr.strip()}); "
                           "the held jobs were cancelled")
