"""What default MLflow tracking adds: `python benchmarks/tracking.py [--rounds N] [--jobs N]`.

Baseline, measured in the same run: the same command with ``tracking=none``.

1. one ``repro run`` (default data) with the default SQLite tracking vs ``tracking=none``:
   target at most +0.5 s;
2. a sweep of ``--jobs`` seeds (joblib launcher, 2 workers) with tracking vs without: target at
   most +0.2 s per job.

Each measurement uses a fresh copy of a migrated store (the one-off schema migration is not
charged) and a warm stage cache shared by both arms, so both do the same pipeline work. The
pairs alternate (none, mlflow, mlflow, none, ...) so that a drift of the machine's load hits both
arms alike; medians are printed.
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

def _check_recorded(db: Path, n_runs: int) -> None:
    """Exit unless the store at ``db`` holds ``n_runs`` FINISHED runs, each with metrics and
    (all but a sweep's parent) artefacts: the tracked arm must have recorded what it timed."""
    from mlflow import MlflowClient

    client = MlflowClient(tracking_uri=f"sqlite:///{db}")
    runs = [r for e in client.search_experiments() for r in client.search_runs([e.experiment_id])]
    finished = [r for r in runs if r.info.status == "FINISHED" and r.data.metrics]
    jobs = [r for r in finished if r.data.tags.get("repro.role") != "sweep"]
    if len(finished) != n_runs or not all(client.list_artifacts(r.info.run_id) for r in jobs):
        sys.exit(f"benchmark: {db} holds {len(finished)} finished run(s) with metrics (expected {n_runs}) "
                 f"or a job run without artefacts: the tracked command did not record what was timed")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=6)
    args = parser.parse_args()
    from mlflow import MlflowClient

    with tempfile.TemporaryDirectory(prefix="repro-tracking-") as tmp_name:
        tmp = Path(tmp_name)
        template = tmp / "template.db"
        MlflowClient(tracking_uri=f"sqlite:///{template}").search_experiments(max_results=1)
        base_env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / "cache")}
        seeds = f"seed=range({args.jobs})"
        # sweep.resume=false: every job computes (from the warm stage cache) in both arms
        commands = {"run": ["run"], "sweep": ["run", "-m", seeds, "sweep.resume=false"]}
        timed_run([REPRO, "run", "-m", seeds, "tracking=none", f"hydra.sweep.dir={tmp / 'warm'}"], cwd=tmp, env=base_env)
        times: dict[tuple[str, str], list[float]] = {}
        for i in range(args.rounds):
            for arm in (("none", "mlflow") if i % 2 == 0 else ("mlflow", "none")):
                for what, cmd in commands.items():
                    db = tmp / f"{what}-{arm}-{i}.db"
                    shutil.copyfile(template, db)
                    where = f"hydra.sweep.dir={tmp / f'{what}-{arm}-{i}'}" if what == "sweep" else \
                        f"hydra.run.dir={tmp / f'{what}-{arm}-{i}'}"
                    extra = ["tracking=none"] if arm == "none" else []
                    env = {**base_env, "MLFLOW_TRACKING_URI": f"sqlite:///{db}"}
                    times.setdefault((what, arm), []).append(timed_run([REPRO, *cmd, *extra, where], cwd=tmp, env=env))
                    if arm == "mlflow":  # a figure of a run that was not recorded is not a measurement
                        _check_recorded(db, 1 if what == "run" else args.jobs + 1)
        med = {k: statistics.median(v) for k, v in times.items()}
        run_add = med[("run", "mlflow")] - med[("run", "none")]
        job_add = (med[("sweep", "mlflow")] - med[("sweep", "none")]) / args.jobs
        print(f"repro run: tracking=none {med[('run', 'none')]:.2f} s, default MLflow {med[('run', 'mlflow')]:.2f} s "
              f"-> {run_add:+.2f} s (target <= +0.5 s)")
        print(f"sweep of {args.jobs} jobs: tracking=none {med[('sweep', 'none')]:.2f} s, default MLflow "
              f"{med[('sweep', 'mlflow')]:.2f} s -> {job_add:+.2f} s per job (target <= +0.2 s)")
        print(f"medians of {args.rounds} round(s); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
