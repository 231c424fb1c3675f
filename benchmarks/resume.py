"""Rerunning a finished sweep: `python benchmarks/resume.py [--experiment NAME] [--small]`.

Runs the same `repro run -m experiment=ablation_covariance` command twice in a fresh directory
(fresh stage cache and a fresh copy of a migrated SQLite MLflow store), with default MLflow
tracking and the joblib launcher, and prints both wall times and their ratio.

Baseline, measured in the same run: the first run of the command (everything computed).
Target: the second run -- every job already done, resumed in place -- takes under 10 % of
the first, and leaves one sweep directory, one parent run and one child run per job.

``--small`` runs the sweep on the test suite's small data (60 frames, few persons): a smaller
first run, so the ratio is a harder test of the fixed costs of a rerun.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

SMALL = ["data.synth.n_frames=60", "data.synth.splits.train_persons=3", "data.synth.splits.train_videos_per_gesture=6",
         "data.synth.splits.test_videos_per_gesture=2", "data.synth.splits.people_persons=6",
         "data.synth.splits.people_gestures_per_person=2", "data.min_valid_frames=20", "metrics.timing_repeats=1"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="ablation_covariance")
    parser.add_argument("--small", action="store_true", help="the test suite's small data")
    args = parser.parse_args()
    from mlflow import MlflowClient

    with tempfile.TemporaryDirectory(prefix="repro-resume-") as tmp_name:
        tmp = Path(tmp_name)
        db = tmp / "mlruns.db"
        MlflowClient(tracking_uri=f"sqlite:///{db}").search_experiments(max_results=1)  # migrate once, not timed
        env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{db}", "REPRO_CACHE_DIR": str(tmp / "cache")}
        command = [str(REPRO), "run", "-m", f"experiment={args.experiment}", *(SMALL if args.small else [])]
        first = timed_run(command, cwd=tmp, env=env)
        second = timed_run(command, cwd=tmp, env=env, log=tmp / "second.log")
        sweeps = list((tmp / "multirun").iterdir())
        client = MlflowClient(tracking_uri=f"sqlite:///{db}")
        runs = client.search_runs([client.get_experiment_by_name("repro").experiment_id], max_results=5000)
        parents = [r for r in runs if r.data.tags.get("repro.role") == "sweep"]
        n_jobs = sum(1 for d in sweeps[0].iterdir() if d.is_dir() and d.name.isdigit())
        print(f"{' '.join(command[1:])}: {n_jobs} jobs")
        print(f"first run (baseline, everything computed): {first:.1f} s")
        print(f"second run (nothing left, resumed in place): {second:.1f} s")
        print(f"second / first: {second / first:.1%} (target < 10 %)")
        resumed = [line.split("] ", 1)[-1] for line in (tmp / "second.log").read_text().splitlines() if "resume:" in line]
        print(f"second run: {resumed[0] if resumed else 'no resume line in its log'}")
        print(f"sweep directories: {len(sweeps)}; parent runs: {len(parents)}; child runs: {len(runs) - len(parents)} "
              f"(target: 1, 1, {n_jobs}); load average {os.getloadavg()[0]:.1f}")
        shutil.rmtree(tmp / "multirun", ignore_errors=True)


if __name__ == "__main__":
    main()
