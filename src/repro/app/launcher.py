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
from typing import Any, Sequence

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, filter_overrides, run_job
from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf
from hydra_plugins.hydra_submitit_launcher.submitit_launcher import SlurmLauncher
from omegaconf import OmegaConf, open_dict

from repro.app.sweep_resume import finished_jobs

__all__ = ["ResumingSlurmLauncher"]

log = logging.getLogger("repro.app.launcher")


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
        # Submit first (sbatch returns at once), then reuse the finished jobs while they queue.
        jobs = self._submit(todo) if todo else []
        returns = {idx: self._run_here(idx, o) for idx, o in done}
        returns.update((idx, job.results()[0]) for (idx, _), job in zip(todo, jobs))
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

    def _submit(self, numbered: list[tuple[int, list[str]]]) -> list[Any]:
        """One SLURM job array of the given (job number, overrides), as the parent class
        builds it (same executor parameters), but keeping each job's own number."""
        import submitit

        init_keys = {"submitit_folder", "max_num_timeout"}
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
        state = Singleton.get_state()
        for idx, overrides in numbered:
            log.info("\t#%d : %s", idx, " ".join(filter_overrides(overrides)))
        jobs = executor.map_array(self, [o for _, o in numbered], ["hydra.sweep.dir"] * len(numbered),
                                  [idx for idx, _ in numbered], [f"job_id_for_{idx}" for idx, _ in numbered],
                                  [state] * len(numbered))
        _release(sorted({job.job_id.split("_")[0] for job in jobs}))
        return jobs


def _release(array_ids: list[str]) -> None:
    """Let held SLURM arrays start; if they cannot be released, cancel them (never leave held jobs)."""
    import subprocess

    proc = subprocess.run(["scontrol", "release", ",".join(array_ids)], capture_output=True, text=True)
    if proc.returncode != 0:
        subprocess.run(["scancel", *array_ids], capture_output=True)
        raise RuntimeError(f"scontrol release {','.join(array_ids)} failed ({proc.stderr.strip()}); "
                           "the held jobs were cancelled")
