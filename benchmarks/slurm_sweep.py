"""Launch and rerun cost per job of SLURM sweeps of tiny jobs: `python benchmarks/slurm_sweep.py`.

Needs the local cluster (`make cluster-up`, docs/cluster.md). For each size N (default 16, 256
and 1000) it runs ``repro run -m hydra/launcher=slurm seed=0..N-1`` on small data with
``tracking=none`` and ``hydra.launcher.jobs_per_task`` (default 16: 1,000 jobs are 63 tasks),
each size with a fresh sweep directory, stage cache and resume index, then the same command
again (a rerun of the finished sweep: nothing is submitted).

Printed per size:

1. ``launch``: seconds from the command's start to its ``submitted N jobs as ...`` log line
   (every job's config composed, resume-checked and submitted with sbatch);
2. ``sweep``: wall time of the whole sweep (all jobs COMPLETED on the cluster);
3. ``rerun``: wall time of the rerun;
4. per job: ``(x_N - x_1) / (N - 1)`` for launch and rerun, against the baseline measured in the
   same run: the same command with 1 job (its time is the fixed cost). Target (issue 24):
   at most 0.050 s per job; the ratio to it is printed.

``--sizes 16,256`` picks sizes; ``--no-rerun`` skips the reruns; ``--jobs-per-task N``.
The numbers depend on the cluster's other load (a shared node queues the tasks): launch and
rerun do not wait for a node, the sweep's wall time does.
"""
from __future__ import annotations

import argparse
import os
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


def sweep(tmp: Path, n: int, jobs_per_task: int) -> dict[str, float]:
    """One sweep of ``n`` jobs, then (unless told not to) its rerun: seconds to submission, wall."""
    sweep_dir = tmp / f"sweep-{n}"
    seeds = ",".join(str(s) for s in range(n)) if n > 1 else "0"
    cmd = [str(REPRO), "run", "-m", "hydra/launcher=slurm", *SMALL, f"seed={seeds}", "tracking=none",
           f"hydra.launcher.jobs_per_task={jobs_per_task}", f"hydra.sweep.dir={sweep_dir}"]
    env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / f"cache-{n}")}
    out: dict[str, float] = {}
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=tmp, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: list[str] = []

    def read() -> None:
        for line in proc.stdout:
            lines.append(line)
            if "launch" not in out and "] submitted " in line:
                out["launch"] = time.perf_counter() - start
                print(f"  {n} jobs: submitted after {out['launch']:.2f} s", flush=True)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    proc.wait()
    reader.join()
    out["sweep"] = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"sweep of {n} jobs failed ({proc.returncode}):\n{''.join(lines[-30:])}")
    if "launch" not in out:
        sys.exit(f"sweep of {n} jobs: no 'submitted' line (was anything submitted?):\n{''.join(lines[-30:])}")
    return {**out, "cmd": cmd, "env": env, "cwd": tmp}  # type: ignore[dict-item]


def rerun(run: dict) -> float:
    start = time.perf_counter()
    proc = subprocess.run(run["cmd"], cwd=run["cwd"], env=run["env"],
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0 or "] submitted " in proc.stdout + proc.stderr:
        sys.exit(f"rerun failed or submitted jobs again ({proc.returncode}):\n{(proc.stdout + proc.stderr)[-3000:]}")
    return wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,256,1000")
    parser.add_argument("--jobs-per-task", type=int, default=16)
    parser.add_argument("--no-rerun", action="store_true")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    with tempfile.TemporaryDirectory(prefix="repro-slurm-bench-") as name:
        tmp = Path(name)
        base = sweep(tmp, 1, args.jobs_per_task)
        base["rerun"] = rerun(base) if not args.no_rerun else float("nan")
        print(f"baseline (1 job): launch {base['launch']:.2f} s, sweep {base['sweep']:.2f} s, "
              f"rerun {base['rerun']:.2f} s", flush=True)
        for n in sizes:
            run = sweep(tmp, n, args.jobs_per_task)
            run["rerun"] = rerun(run) if not args.no_rerun else float("nan")
            per_launch = (run["launch"] - base["launch"]) / (n - 1)
            per_rerun = (run["rerun"] - base["rerun"]) / (n - 1)
            tasks = -(-n // args.jobs_per_task)
            print(f"{n} jobs ({tasks} tasks): launch {run['launch']:.2f} s, sweep {run['sweep']:.2f} s, "
                  f"rerun {run['rerun']:.2f} s | per job: launch {per_launch * 1000:.1f} ms "
                  f"({per_launch / TARGET_S:.2f} x target), rerun {per_rerun * 1000:.1f} ms "
                  f"({per_rerun / TARGET_S:.2f} x target)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
