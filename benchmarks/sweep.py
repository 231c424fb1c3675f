"""72-job ablation sweep and per-job MLflow overhead: `python benchmarks/sweep.py [--full]`.

The sweep is ``repro run -m experiment=ablation_covariance_feature`` (4 covariance types x
3 features x 6 seeds = 72 jobs) on the default data with the joblib launcher (2 workers),
each time with an empty stage cache and results index.

Baseline, measured in the same run: the same sweep with ``tracking=none``.

Printed:

1. wall time of the sweep with MLflow tracking (target: at most 180 s on this 2-core machine);
2. per-job MLflow overhead, two ways (target: under 0.2 s per job):
   a. end to end: (wall with MLflow - wall of the baseline) / 72, i.e. what a user waits
      for, including ``import mlflow`` and opening the store in each worker;
   b. in the job: the mean time each job spent in tracking calls (``tracking_overhead_s``
      in summary.csv; with 2 workers this is about twice the wall-clock share of (a));
3. ``--full``: also the sweep without the stage cache, to show what the cache saves.

The MLflow store is a fresh copy of a migrated SQLite store, so the one-off schema migration
(1.5-5 s) is not charged to the sweep.
"""
from __future__ import annotations

import argparse
import csv
import os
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


def sweep(tmp: Path, name: str, *extra: str, env: dict) -> tuple[float, list[dict]]:
    sweep_dir = tmp / name
    cache = tmp / f"cache-{name}"
    start = time.perf_counter()
    proc = subprocess.run(
        [str(REPRO), "run", "-m", "experiment=ablation_covariance_feature", f"hydra.sweep.dir={sweep_dir}", *extra],
        cwd=tmp, env={**os.environ, **env, "REPRO_CACHE_DIR": str(cache)}, capture_output=True, text=True,
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"{name}: sweep failed ({proc.returncode}):\n{proc.stderr[-4000:]}")
    with open(sweep_dir / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if len(rows) != N_JOBS or any(r["status"] != "ok" for r in rows):
        sys.exit(f"{name}: expected {N_JOBS} ok jobs, got {[r['status'] for r in rows]}")
    return wall, rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="also time the sweep without the stage cache")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="repro-sweep-bench-") as d:
        tmp = Path(d)
        from mlflow import MlflowClient

        template = tmp / "template.db"
        MlflowClient(tracking_uri=f"sqlite:///{template}").search_experiments(max_results=1)
        db = tmp / "mlruns.db"
        shutil.copyfile(template, db)
        tracked = {"MLFLOW_TRACKING_URI": f"sqlite:///{db}"}

        print(f"{N_JOBS}-job sweep: repro run -m experiment=ablation_covariance_feature (joblib, 2 workers)", flush=True)
        base_wall, _ = sweep(tmp, "none", "tracking=none", env={})
        print(f"  baseline, tracking=none      : {base_wall:7.1f} s wall ({base_wall / N_JOBS:.3f} s/job)", flush=True)
        wall, rows = sweep(tmp, "mlflow", env=tracked)
        print(f"  with MLflow (SQLite store)   : {wall:7.1f} s wall ({wall / N_JOBS:.3f} s/job)   "
              f"target <= 180 s: {'met' if wall <= 180 else 'NOT met'}", flush=True)
        per_job = (wall - base_wall) / N_JOBS
        in_job = [float(r["tracking_overhead_s"]) for r in rows]
        print(f"  MLflow overhead, end to end  : {per_job:+.3f} s/job  (= ({wall:.1f} - {base_wall:.1f}) / {N_JOBS}; "
              f"ratio to baseline {wall / base_wall:.3f})   target < 0.2 s/job: {'met' if per_job < 0.2 else 'NOT met'}")
        print(f"  MLflow overhead, inside jobs : mean {statistics.mean(in_job):.3f} s, median "
              f"{statistics.median(in_job):.3f} s, max {max(in_job):.3f} s per job (first job of a worker "
              "pays import mlflow + opening the store)")
        client = MlflowClient(tracking_uri=tracked["MLFLOW_TRACKING_URI"])
        exp = client.get_experiment_by_name("repro")
        runs = client.search_runs([exp.experiment_id], max_results=1000)
        parents = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
        kids = [r for r in runs if parents and r.data.tags.get("mlflow.parentRunId") == parents[0].info.run_id]
        print(f"  MLflow store: {len(parents)} parent run, {len(kids)} nested runs, "
              f"statuses {sorted({r.info.status for r in runs})}")
        if args.full:
            nc_wall, _ = sweep(tmp, "nocache", "tracking=none", "cache.enabled=false", env={})
            print(f"  tracking=none, cache off     : {nc_wall:7.1f} s wall (the stage cache saves "
                  f"{nc_wall - base_wall:.1f} s, ratio {base_wall / nc_wall:.3f})")


if __name__ == "__main__":
    main()
