"""Launch and rerun cost per job of SLURM sweeps of tiny jobs: `python benchmarks/slurm_sweep.py`.

Needs the local cluster (`make cluster-up`, docs/cluster.md). For each size N (default 16, 256
and 1000) it runs ``repro run -m hydra/launcher=slurm seed=0..N-1`` on small data with
``tracking=none`` (or ``--tracking URI``) and ``hydra.launcher.jobs_per_task`` (default 16:
1,000 jobs are 63 tasks), each size with a fresh sweep directory, stage cache and resume index,
then the same command again (a rerun of the finished sweep: nothing is submitted).

Printed per size:

1. ``launch``: seconds from the command's start to its ``submitted N jobs as ...`` log line
   (every job's config composed, resume-checked and submitted with sbatch), in wall time and in
   CPU time of the sweep process and the commands it waited for (sbatch, scontrol) up to then;
2. ``sweep``: wall time of the whole sweep (all jobs COMPLETED on the cluster);
3. ``rerun``: wall and CPU time of the rerun;
4. per job: ``(x_N - x_1) / (N - 1)`` for launch and rerun, against the baseline measured in the
   same run: the same command with 1 job (its time is the fixed cost). Target (issue 24):
   at most 0.050 s per job; the ratio to it is printed, for wall and CPU time;
5. the outcome: the jobs' ``job.json`` statuses, the sacct states of the sweep's SLURM tasks
   (one line per task, the last run of a requeued one), and the 1-minute load average at the end.

On a shared machine the CPU figures are the stable ones: the wall figures grow with the other
load (the load average is printed with them). ``--sizes 16,256`` picks sizes; ``--no-rerun``
skips the reruns; ``--jobs-per-task N``; ``--keep DIR`` works in DIR (kept afterwards, for
sacct, the job directories, MLflow) instead of a temporary directory.
"""
from __future__ import annotations

import argparse
import collections
import contextlib
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPRO = Path(sys.executable).with_name("repro")
TARGET_S = 0.050
SMALL = ["data.synth.n_frames=60", "data.synth.splits.train_persons=3", "data.synth.splits.train_videos_per_gesture=6",
         "data.synth.splits.test_videos_per_gesture=2", "data.min_valid_frames=20", "metrics.timing_repeats=1",
         "data.synth.splits.people_persons=0", "baseline=none"]
_TICK = os.sysconf("SC_CLK_TCK")


def _cpu_of(pid: int) -> float:
    """CPU seconds of a running process and of the children it has waited for (/proc/PID/stat:
    utime, stime, cutime, cstime)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return sum(int(f) for f in fields[11:15]) / _TICK


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sweep(tmp: Path, n: int, jobs_per_task: int, tracking: list[str]) -> dict:
    """One sweep of ``n`` jobs: seconds (wall and CPU) to submission, wall of the whole sweep."""
    sweep_dir = tmp / f"sweep-{n}"
    seeds = ",".join(str(s) for s in range(n)) if n > 1 else "0"
    cmd = [str(REPRO), "run", "-m", "hydra/launcher=slurm", *SMALL, f"seed={seeds}", *tracking,
           f"hydra.launcher.jobs_per_task={jobs_per_task}", f"hydra.sweep.dir={sweep_dir}"]
    env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / f"cache-{n}")}
    out: dict = {"cmd": cmd, "env": env, "cwd": tmp, "dir": sweep_dir}
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=tmp, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            lines.append(line)
            if "launch" not in out and "] submitted " in line:
                out["launch"] = time.perf_counter() - start
                with contextlib.suppress(OSError):
                    out["launch_cpu"] = _cpu_of(proc.pid)
                print(f"  {n} jobs: submitted after {out['launch']:.2f} s "
                      f"({out.get('launch_cpu', float('nan')):.2f} s CPU)", flush=True)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    proc.wait()
    reader.join()
    out["sweep"] = time.perf_counter() - start
    (tmp / f"sweep-{n}.log").write_text("".join(lines))
    if proc.returncode != 0:
        sys.exit(f"sweep of {n} jobs failed ({proc.returncode}):\n{''.join(lines[-30:])}")
    if "launch" not in out:
        sys.exit(f"sweep of {n} jobs: no 'submitted' line (was anything submitted?):\n{''.join(lines[-30:])}")
    return out


def rerun(run: dict) -> tuple[float, float]:
    """Wall and CPU seconds of the same command again (it must submit nothing)."""
    cpu0, start = _children_cpu(), time.perf_counter()
    proc = subprocess.run(run["cmd"], cwd=run["cwd"], env=run["env"], capture_output=True, text=True)
    wall, cpu = time.perf_counter() - start, _children_cpu() - cpu0
    if proc.returncode != 0 or "] submitted " in proc.stdout + proc.stderr:
        sys.exit(f"rerun failed or submitted jobs again ({proc.returncode}):\n{(proc.stdout + proc.stderr)[-3000:]}")
    return wall, cpu


def outcome(sweep_dir: Path) -> str:
    """The jobs' job.json statuses and the sacct states of the sweep's SLURM tasks."""
    statuses = collections.Counter()
    for record in sweep_dir.glob("*/job.json"):
        statuses[json.loads(record.read_text()).get("status")] += 1
    # submitit's folder per attempt holds one directory per task, named by its SLURM id ("118_3")
    arrays = sorted({p.name.split("_")[0] for p in sweep_dir.glob(".submitit/*/*")
                     if p.is_dir() and p.name.split("_")[0].isdigit()})
    states: collections.Counter = collections.Counter()
    if arrays:
        proc = subprocess.run(["sacct", "-n", "-X", "-P", "-j", ",".join(arrays), "-o", "JobID,State"],
                              capture_output=True, text=True)
        last = {}  # a requeued task has one line per run: its last one counts
        for line in proc.stdout.splitlines():
            if "|" in line:
                task, state = line.split("|", 1)
                last[task] = state.split()[0]
        states.update(last.values())
    return (f"job.json {dict(statuses)}; sacct over {len(arrays)} array(s) {dict(states)}; "
            f"load average {os.getloadavg()[0]:.1f}")


def _per_job(x: float, base: float, n: int) -> str:
    per = (x - base) / (n - 1)
    return f"{per * 1000:.1f} ms ({per / TARGET_S:.2f} x target)"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,256,1000")
    parser.add_argument("--jobs-per-task", type=int, default=16)
    parser.add_argument("--no-rerun", action="store_true")
    parser.add_argument("--tracking", metavar="URI", help="log to this MLflow server (default: tracking=none)")
    parser.add_argument("--keep", metavar="DIR", type=Path, help="work in DIR and keep it (must not exist)")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    if any(n < 2 for n in sizes):
        sys.exit(f"--sizes: expected sizes of at least 2 jobs (1 is the baseline), got {args.sizes}")
    tracking = [f"tracking.uri={args.tracking}"] if args.tracking else ["tracking=none"]
    with contextlib.ExitStack() as stack:
        if args.keep is not None:
            args.keep.mkdir(parents=True, exist_ok=False)
            tmp = args.keep.resolve()
        else:
            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="repro-slurm-bench-")))
        nan = (float("nan"), float("nan"))
        base = sweep(tmp, 1, args.jobs_per_task, tracking)
        base["rerun"], base["rerun_cpu"] = rerun(base) if not args.no_rerun else nan
        print(f"baseline (1 job): launch {base['launch']:.2f} s ({base.get('launch_cpu', float('nan')):.2f} s CPU), "
              f"sweep {base['sweep']:.2f} s, rerun {base['rerun']:.2f} s ({base['rerun_cpu']:.2f} s CPU); "
              f"{outcome(base['dir'])}", flush=True)
        for n in sizes:
            run = sweep(tmp, n, args.jobs_per_task, tracking)
            print(f"  {n} jobs: sweep done after {run['sweep']:.2f} s; {outcome(run['dir'])}", flush=True)
            run["rerun"], run["rerun_cpu"] = rerun(run) if not args.no_rerun else nan
            tasks = -(-n // args.jobs_per_task)
            print(f"{n} jobs ({tasks} tasks): launch {run['launch']:.2f} s, sweep {run['sweep']:.2f} s, "
                  f"rerun {run['rerun']:.2f} s | per job: launch wall {_per_job(run['launch'], base['launch'], n)}, "
                  f"CPU {_per_job(run.get('launch_cpu', float('nan')), base.get('launch_cpu', float('nan')), n)}; "
                  f"rerun wall {_per_job(run['rerun'], base['rerun'], n)}, "
                  f"CPU {_per_job(run['rerun_cpu'], base['rerun_cpu'], n)}; "
                  f"load average {os.getloadavg()[0]:.1f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
