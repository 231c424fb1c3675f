"""72-job ablation sweep and per-job MLflow overhead: `python benchmarks/sweep.py [--full]`.

The sweep is ``repro run -m experiment=ablation_covariance_feature`` (4 covariance types x
3 features x 6 seeds = 72 jobs) on the default data with the joblib launcher (2 workers),
each time with an empty stage cache and results index.

Baseline, measured in the same run: the same sweep with ``tracking=none``.

Printed:

1. wall time of the sweep with MLflow tracking (target: at most 180 s on this 2-core machine);
2. per-job MLflow overhead, three ways (target: under 0.2 s per job):
   a. wall, end to end: (wall with MLflow - wall of the baseline) / 72, i.e. what a user
      waits for, including ``import mlflow`` and opening the store in each worker;
   b. CPU, end to end: the same difference in CPU seconds of the whole process tree
      (user + sys of the command and its workers) -- far less sensitive than wall time to
      other load on the machine (on a shared VM, wall times of identical sweeps differ by 2x);
   c. in the job: the mean time each job spent in tracking calls (``tracking_overhead_s``
      in summary.csv);
3. ``--full``: also the sweep without the stage cache, to show what the cache saves.

``--rounds N`` (default 2) repeats the pair in the order baseline, MLflow, MLflow, baseline, ...
so that a drift of the machine's load affects both alike; medians are printed.

The MLflow store is a fresh copy of a migrated SQLite store, so the one-off schema migration
(1.5-5 s) is not charged to the sweep.
"""
from __future__ import annotations

import argparse
import csv
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPRO = Path(sys.executable).with_name("repro")
N_JOBS = 72


def sweep(tmp: Path, name: str, *extra: str, env: dict) -> tuple[float, float, list[dict]]:
    """Run the 72-job sweep; wall seconds, CPU seconds of the process tree, summary rows."""
    sweep_dir = tmp / name
    cache = tmp / f"cache-{name}"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(
        [str(REPRO), "run", "-m", "experiment=ablation_covariance_feature", f"hydra.sweep.dir={sweep_dir}", *extra],
        cwd=tmp, env={**os.environ, **env, "REPRO_CACHE_DIR": str(cache)}, capture_output=True, text=True,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        sys.exit(f"{name}: sweep failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    with open(sweep_dir / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if len(rows) != N_JOBS or any(r["status"] != "ok" for r in rows):
        sys.exit(f"{name}: expected {N_JOBS} ok jobs, got {[r['status'] for r in rows]}")
    return wall, cpu, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also time the sweep without the stage cache")
    parser.add_argument("--rounds", type=int, default=2, help="baseline/MLflow pairs (medians are printed)")
    args = parser.parse_args()
    median = statistics.median
    with tempfile.TemporaryDirectory(prefix="repro-sweep-bench-") as d:
        tmp = Path(d)
        from mlflow import MlflowClient

        template = tmp / "template.db"
        MlflowClient(tracking_uri=f"sqlite:///{template}").search_experiments(max_results=1)
        print(f"{N_JOBS}-job sweep: repro run -m experiment=ablation_covariance_feature (joblib, 2 workers), "
              f"{args.rounds} round(s)", flush=True)
        base, tracked, in_job = [], [], []
        for i in range(args.rounds):
            order = ("none", "mlflow") if i % 2 == 0 else ("mlflow", "none")
            for kind in order:
                if kind == "none":
                    wall, cpu, _ = sweep(tmp, f"none{i}", "tracking=none", env={})
                    base.append((wall, cpu))
                else:
                    db = tmp / f"mlruns{i}.db"
                    shutil.copyfile(template, db)
                    uri = f"sqlite:///{db}"
                    wall, cpu, rows = sweep(tmp, f"mlflow{i}", env={"MLFLOW_TRACKING_URI": uri})
                    tracked.append((wall, cpu))
                    in_job += [float(r["tracking_overhead_s"]) for r in rows]
                    client = MlflowClient(tracking_uri=uri)
                    runs = client.search_runs([client.get_experiment_by_name("repro").experiment_id], max_results=1000)
                    parents = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
                    kids = [r for r in runs if parents and r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
                    store = (f"{len(parents)} parent run, {len(kids)} nested runs, statuses "
                             f"{sorted({r.info.status for r in runs})}")
                print(f"  round {i + 1} {kind:<6}: {wall:6.1f} s wall, {cpu:6.1f} s CPU", flush=True)
        bw, bc = median(w for w, _ in base), median(c for _, c in base)
        tw, tc = median(w for w, _ in tracked), median(c for _, c in tracked)
        print(f"  baseline, tracking=none      : {bw:7.1f} s wall ({bw / N_JOBS:.3f} s/job), {bc:.1f} s CPU")
        print(f"  with MLflow (SQLite store)   : {tw:7.1f} s wall ({tw / N_JOBS:.3f} s/job), {tc:.1f} s CPU   "
              f"target <= 180 s: {'met' if tw <= 180 else 'NOT met'}")
        per_wall, per_cpu = (tw - bw) / N_JOBS, (tc - bc) / N_JOBS
        print(f"  MLflow overhead, wall        : {per_wall:+.3f} s/job (ratio to baseline {tw / bw:.3f})   "
              f"target < 0.2 s/job: {'met' if per_wall < 0.2 else 'NOT met'}")
        print(f"  MLflow overhead, CPU         : {per_cpu:+.3f} CPU s/job (ratio to baseline {tc / bc:.3f}; "
              f"2 workers share 2 cores, so ~{per_cpu / 2:.3f} s/job of wall on an idle machine)")
        print(f"  MLflow overhead, inside jobs : mean {statistics.mean(in_job):.3f} s, median "
              f"{statistics.median(in_job):.3f} s, max {max(in_job):.3f} s per job (the first job of each worker "
              "pays import mlflow + opening the store)")
        print(f"  MLflow store: {store}")
        if args.full:
            nc_wall, nc_cpu, _ = sweep(tmp, "nocache", "tracking=none", "cache.enabled=false", env={})
            print(f"  tracking=none, cache off     : {nc_wall:7.1f} s wall, {nc_cpu:.1f} s CPU (the stage cache "
                  f"saves {nc_wall - bw:.1f} s wall; cached/uncached {bw / nc_wall:.3f})")


if __name__ == "__main__":
    main()
