"""Launch and rerun cost of a sweep, per job: `python benchmarks/sweep_launch.py [--sizes 16,256,1000]`.

Tiny jobs: the test suite's small data, ``tracking=none``, the local (joblib) launcher,
``seed=range(N)``, one fresh stage cache and resume index for the whole benchmark.

Printed first: a real 16-job sweep (everything computed), its rerun, and a rerun that cannot be
taken as unchanged (every job launched, each finding its own result). Then for each size N (and
N = 1, which gives the fixed cost):

1. **launch**: wall time from starting ``repro run -m ... seed=range(N)`` to the launcher's
   ``Launching jobs`` line (everything the sweep process does before handing jobs to the
   workers) and to the first job's ``job.json`` (a worker started a job); the command is then
   stopped: the jobs themselves are not measured.
2. **resume check**: :func:`repro.app.sweep_resume.finished_jobs` over the N jobs, in this
   process (what the SLURM launcher asks before submitting).
3. **rerun of a finished sweep**: wall time of the same command run again once every job has
   finished. The jobs are made trivial: the finished state is written by this benchmark from
   the one real job -- each job directory a copy of that job's files, its ``job.json`` carrying
   its own run key (derived by ``JobConfigs`` and checked against the key the job itself wrote
   when the launch run started it), its result registered in the resume index, ``sweep.json``
   marked complete -- so only the rerun's own cost is measured.

Per-job figures are (time - the same time at N = 1) / N, in wall seconds and in CPU seconds (of
the sweep process up to the launch; of the command and its children for a rerun; of this
process for the resume check): on a shared machine the CPU figures are the stable ones.

Baselines, measured in the same run, on 16 jobs: the launch with Hydra's basic sweeper
(``hydra/sweeper=basic``), which composes every job in the sweep process before launching;
the resume check with one full Hydra composition per job (``load_sweep_config``), as the SLURM
launcher and the callback did before.

Target (issue 24): launch and rerun each at most 50 ms per job plus a fixed cost of a few seconds.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

ROOT = Path(__file__).resolve().parents[1]
SMALL = ["data.synth.n_frames=60", "data.synth.splits.train_persons=3", "data.synth.splits.train_videos_per_gesture=6",
         "data.synth.splits.test_videos_per_gesture=2", "data.synth.splits.people_persons=6",
         "data.synth.splits.people_gestures_per_person=2", "data.min_valid_frames=20", "metrics.timing_repeats=1",
         "tracking=none"]
TARGET_S = 0.050


def command(n: int, sweep_dir: Path, *extra: str) -> list[str]:
    return [str(REPRO), "run", "-m", *SMALL, f"seed=range({n})", *extra, f"hydra.sweep.dir={sweep_dir}"]


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) the process ``pid`` has used so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def launch(argv: list[str], sweep_dir: Path, env: dict, timeout: float = 900) -> tuple[float, float, float]:
    """Seconds from start to the ``Launching jobs`` line, CPU seconds the sweep process had used
    by then, and seconds to the first ``job.json``; then the command (its whole process group:
    the sweep process and its workers) is stopped."""
    start = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=sweep_dir.parent, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    launched: list[float] = []
    tail: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            tail[:] = (tail + [line])[-30:]
            if not launched and "Launching jobs" in line:
                launched.append(time.perf_counter() - start)
                launched.append(_cpu_s(proc.pid))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    first = None
    try:
        while time.perf_counter() - start < timeout:
            if first is None and any(sweep_dir.glob("*/job.json")):
                first = time.perf_counter() - start
            if first is not None and launched:
                break
            if proc.poll() is not None:
                raise SystemExit(f"`{' '.join(argv[1:])}` ended (exit {proc.returncode}) before a job started:\n"
                                 + "".join(tail))
            time.sleep(0.01)
        else:
            raise SystemExit(f"`{' '.join(argv[1:])}`: no job started within {timeout} s")
    finally:
        _stop(proc)
    reader.join(5)
    return launched[0], launched[1], first


def _stop(proc: subprocess.Popen) -> None:
    """Ctrl-C to the command's process group, then SIGKILL until no process of the group is left:
    a worker still writing its job directory would race with :func:`fabricate_finished`."""
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(20)
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        pass
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            return
        if proc.poll() is None:
            proc.wait()
        time.sleep(0.2)
    raise SystemExit(f"process group {proc.pid} still alive 60 s after SIGKILL")


def timed_cpu(argv: list[str], **kwargs) -> tuple[float, float]:
    """:func:`timed_run` plus the CPU seconds of the command and its children."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = timed_run(argv, **kwargs)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _master(argv: list[str]):
    """The composed config of the sweep command (as its sweep process holds it) and Hydra's loader."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3")
    loader = GlobalHydra.instance().config_loader()
    return loader.load_configuration("run", argv[3:], run_mode=RunMode.MULTIRUN), loader


def resume_check(n: int, sweep_dir: Path, full: bool = False) -> tuple[float, float]:
    """Wall and CPU seconds to answer "which of the N jobs are finished" (``full``: one Hydra
    composition per job)."""
    from omegaconf import OmegaConf

    from repro.app.sweep_compose import _task_config, expand_sweep
    from repro.app.sweep_resume import finished_jobs
    from repro.store.cache import StageCache
    from repro.run.experiment import run_key

    master, loader = _master(command(n, sweep_dir))
    jobs = expand_sweep(list(master.hydra.overrides.task))
    start, cpu = time.perf_counter(), time.process_time()
    if full:
        for job in jobs:
            settings = OmegaConf.to_object(_task_config(loader.load_sweep_config(master, job)))
            StageCache(settings.cache.dir, enabled=True, verify=True).load("run", run_key(settings))
    else:
        finished_jobs(master, jobs, config_loader=loader)
    return time.perf_counter() - start, time.process_time() - cpu


def fabricate_finished(n: int, sweep_dir: Path, real_job: Path) -> None:
    """Make ``sweep_dir`` (whose launch run wrote its ``sweep.json``) a finished N-job sweep
    from the one real finished job in ``real_job`` (see the module docstring, 3.)."""
    from repro.app.job_record import read_json, write_json
    from repro.app.job_resume import register
    from repro.app.sweep_compose import JobConfigs, expand_sweep
    from repro.app.sweep_resume import completion, finished_sweep
    from repro.store.cache import StageCache
    from repro.run.manifest import JOB_FILE, RESULTS_FILE, SWEEP_FILE

    state = read_json(sweep_dir / SWEEP_FILE)
    master, loader = _master(command(n, sweep_dir))
    jobs = expand_sweep(list(master.hydra.overrides.task))
    assert jobs == state["planned"], "the benchmark's job list is not the sweep's"
    configs = JobConfigs(master, loader)
    started = {int(p.parent.name): read_json(p) for p in sweep_dir.glob("*/job.json")}
    keys = [configs.run_key(job) for job in jobs]
    for num, record in started.items():  # the jobs the launch run started computed their own keys
        if record and record.get("run_key") and record["run_key"] != keys[num]:
            raise SystemExit(f"job {num}: derived run key {keys[num][:12]} != the job's own {record['run_key'][:12]}")
    template = read_json(real_job / JOB_FILE)
    results = json.loads((real_job / RESULTS_FILE).read_text())
    store = StageCache(str(master.cache.dir), enabled=True, verify=False)
    rows = []
    for num, (job, key) in enumerate(zip(jobs, keys)):
        job_dir = sweep_dir / str(num)
        shutil.rmtree(job_dir, ignore_errors=True)
        shutil.copytree(real_job, job_dir, ignore=shutil.ignore_patterns(JOB_FILE, ".hydra"))
        (job_dir / RESULTS_FILE).write_text(json.dumps({**results, "run_key": key}))
        write_json({**template, "status": "ok", "run_key": key, "overrides": job, "job_num": num,
                    "sweep_id": state["sweep_id"], "output_dir": str(job_dir.resolve()), "inputs": {}}, job_dir / JOB_FILE)
        register(store, key, job_dir)
        rows.append({"job_num": num, "status": "ok", "run_key": key})
    state["complete"] = completion(state, rows)
    assert state["complete"], "the fabricated sweep is not complete"
    write_json(state, sweep_dir / SWEEP_FILE)
    # the rerun's own check, here: a state it would not take would send the rerun through every job
    if not finished_sweep(master, state, jobs, sweep_dir.resolve(), fingerprint_now=state["fingerprint"]):
        raise SystemExit(f"{sweep_dir}: the finished state written is not one a rerun takes as complete")


def changed_rerun(real: Path, tmp: Path, env: dict) -> float:
    """Seconds of a rerun of the finished 16-job sweep ``real`` that the callback cannot take as
    unchanged (``MLFLOW_TRACKING_URI``, which the configs read, differs; tracking is off, so
    nothing else does): every job is launched and finds its own result."""
    log = tmp / "changed-rerun.log"
    wall = timed_run(command(16, real), cwd=tmp, env={**env, "MLFLOW_TRACKING_URI": f"sqlite:///{tmp}/unused.db"},
                     log=log)
    if "16 skipped" not in log.read_text():
        raise SystemExit(f"the changed rerun did not skip every job:\n{log.read_text()[-2000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,256,1000", help="sweep sizes (comma-separated)")
    parser.add_argument("--changed", action="store_true",
                        help="also time a 16-job rerun the callback cannot take as unchanged (every job launched)")
    args = parser.parse_args()
    sizes = sorted({int(s) for s in args.sizes.split(",")} | {16})
    with tempfile.TemporaryDirectory(prefix="repro-sweep-launch-") as tmp_name:
        tmp = Path(tmp_name)
        os.environ["REPRO_CACHE_DIR"] = str(tmp / "cache")  # this process's resume checks read it too
        env = dict(os.environ)
        print(f"sweep launch and rerun, tiny jobs (tracking=none, joblib launcher); load average "
              f"{os.getloadavg()[0]:.1f}", flush=True)
        # the real first run and its rerun, 16 jobs
        real = tmp / "real16"
        first = timed_run(command(16, real), cwd=tmp, env=env)
        rerun16, _ = timed_cpu(command(16, real), cwd=tmp, env=env, log=tmp / "rerun16.log")
        if "nothing changed since" not in (tmp / "rerun16.log").read_text():
            raise SystemExit("the rerun of the finished 16-job sweep did not find it complete")
        print(f"  16 jobs, first run (everything computed): {first:6.1f} s; its rerun {rerun16:5.2f} s", flush=True)
        if args.changed:
            print(f"  16 jobs, rerun with every result valid but the sweep's fingerprint changed (each job launched, "
                  f"checks its files and is skipped): {changed_rerun(real, tmp, env):5.2f} s", flush=True)

        base = {"launch": launch(command(16, tmp / "basic16", "hydra/sweeper=basic"), tmp / "basic16", env)[:2],
                "resume check": resume_check(16, tmp / "basic16", full=True)}
        rows = {}
        for n in [1, *sizes]:
            sweep_dir = tmp / f"n{n}"
            t_launch, c_launch, t_first = launch(command(n, sweep_dir), sweep_dir, env)
            check = resume_check(n, sweep_dir)
            fabricate_finished(n, sweep_dir, real / "0")
            log = tmp / f"rerun{n}.log"
            rerun = timed_cpu(command(n, sweep_dir), cwd=tmp, env=env, log=log)
            if "nothing changed since" not in log.read_text():
                raise SystemExit(f"the rerun of the finished {n}-job sweep did not find it complete")
            rows[n] = {"launch": (t_launch, c_launch), "resume check": check, "rerun": rerun}
            print(f"  {n:5d} job(s), wall / CPU s: launch {t_launch:6.2f} / {c_launch:5.2f} (first job started at "
                  f"{t_first:6.2f}), resume check {check[0]:6.2f} / {check[1]:5.2f}, rerun of the finished sweep "
                  f"{rerun[0]:6.2f} / {rerun[1]:5.2f}", flush=True)
        fixed = rows[1]

        def per_job(times: dict, n: int) -> dict:
            return {k: tuple((t - f) / n for t, f in zip(times[k], fixed[k])) for k in times}

        base_per = per_job(base, 16)
        print("  fixed cost (1 job), wall / CPU s: " + ", ".join(f"{k} {w:.2f} / {c:.2f}" for k, (w, c) in fixed.items()))
        print("  baseline, 16 jobs, one Hydra composition per job (launch: hydra/sweeper=basic; resume check: "
              "load_sweep_config per job), per job over the fixed cost, wall / CPU: "
              + ", ".join(f"{k} {w * 1000:.0f} / {c * 1000:.0f} ms" for k, (w, c) in base_per.items()))
        print("  per job, (time - fixed cost) / N, wall / CPU ms; target <= 50 ms/job:")
        for n in sizes:
            per = per_job(rows[n], n)
            text = ", ".join(f"{k} {w * 1000:6.1f} / {c * 1000:5.1f}"
                             + (f" (baseline / this, CPU: {base_per[k][1] / max(c, 1e-4):5.1f})" if k in base_per else "")
                             for k, (w, c) in per.items())
            met = max(w for w, _ in per.values()) <= TARGET_S
            print(f"    {n:5d} jobs: {text}   target (wall): {'met' if met else 'NOT met'}")
        print(f"  load average at the end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
