"""What default MLflow tracking adds: `python benchmarks/tracking.py [--rounds N] [--jobs N] [--quick]`.

Baseline, measured in the same run: the same command with ``tracking=none``. The budget:

1. a small ``repro run`` (the test suite's small data, warm stage cache): at most +3 s;
2. ``make reproduce``: at most +10 % -- its two computing commands, ``repro multiverse
   name=small`` (a sweep of 8 worlds x 10 seeds) then ``repro run experiment=paper_tables``, with
   the stage cache off so that every arm computes, and the run without its robot stage and
   MediaPipe probe (leaving them out makes the baseline shorter, so the ratio is the stricter
   one); ``--quick`` uses the default config (one seed) instead;
3. a local sweep of ``--jobs`` seeds (joblib launcher, 2 workers, warm stage cache): at most
   +0.3 s per job (the sweep's process imports mlflow once, opens the parent and logs every job;
   the workers never import it).

Each tracked measurement logs into a fresh copy of a migrated SQLite store (the one-off schema
migration is not charged) and is checked afterwards: the store must hold the runs it timed,
FINISHED, with metrics (and artefacts for jobs). Arms alternate (none, mlflow, mlflow, none, ...)
so a drift of the machine's load hits both alike; medians are printed, of wall time (the
budget) and of CPU time (user + system of the command and its workers, which a shared machine
inflates less).
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

SMALL = ["data.synth.n_frames=60", "data.synth.splits.train_persons=3", "data.synth.splits.train_videos_per_gesture=6",
         "data.synth.splits.test_videos_per_gesture=2", "data.synth.splits.people_persons=6",
         "data.synth.splits.people_gestures_per_person=2", "data.min_valid_frames=20", "metrics.timing_repeats=1"]
REPRODUCTION = ["experiment=paper_tables", "robot.enabled=false", "video.detection_probe=null", "cache.enabled=false"]
MULTIVERSE = ["multiverse", "name=small", "cache.enabled=false", "sweep.resume=false"]


def _children_cpu() -> float:
    """User + system CPU seconds of this process's finished children (a command and the workers
    it waited for): next to wall time, a figure a busy machine inflates less."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _n_runs(out: Path) -> int:
    """The MLflow runs a timed command must have left: one per job directory, plus a parent per sweep directory."""
    jobs = sum(1 for _ in out.rglob("job.json"))
    sweeps = sum(1 for _ in out.rglob("sweep.json"))
    return jobs + sweeps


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
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=12)
    parser.add_argument("--quick", action="store_true", help="the default config as the reproduction-sized run")
    args = parser.parse_args()
    from mlflow import MlflowClient

    with tempfile.TemporaryDirectory(prefix="repro-tracking-") as tmp_name:
        tmp = Path(tmp_name)
        template = tmp / "template.db"
        MlflowClient(tracking_uri=f"sqlite:///{template}").search_experiments(max_results=1)
        base_env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / "cache")}
        seeds = f"seed=range({args.jobs})"
        # each arm: its commands, each with where it writes (hydra.run.dir / hydra.sweep.dir under `out`)
        reproduction = ([(["run", "cache.enabled=false"], "run")] if args.quick else
                        [(MULTIVERSE, "sweep"), (["run", *REPRODUCTION], "run")])
        # sweep.resume=false: every job computes (from the warm stage cache) in both arms
        commands = {"small": [(["run", *SMALL], "run")], "reproduction": reproduction,
                    "sweep": [(["run", "-m", seeds, "sweep.resume=false"], "sweep")]}
        timed_run([REPRO, "run", "-m", seeds, "tracking=none", f"hydra.sweep.dir={tmp / 'warm'}"], cwd=tmp, env=base_env)
        timed_run([REPRO, "run", *SMALL, "tracking=none", f"hydra.run.dir={tmp / 'warm-small'}"], cwd=tmp, env=base_env)
        times: dict[tuple[str, str], list[float]] = {}
        cpu: dict[tuple[str, str], list[float]] = {}
        for i in range(args.rounds):
            for arm in (("none", "mlflow") if i % 2 == 0 else ("mlflow", "none")):
                for what, steps in commands.items():
                    db = tmp / f"{what}-{arm}-{i}.db"
                    shutil.copyfile(template, db)
                    out = tmp / f"{what}-{arm}-{i}"
                    extra = ["tracking=none"] if arm == "none" else []
                    env = {**base_env, "MLFLOW_TRACKING_URI": f"sqlite:///{db}"}
                    before = _children_cpu()
                    wall = sum(timed_run([REPRO, *cmd, *extra, f"hydra.{kind}.dir={out / str(k)}"], cwd=tmp, env=env)
                               for k, (cmd, kind) in enumerate(steps))
                    times.setdefault((what, arm), []).append(wall)
                    cpu.setdefault((what, arm), []).append(_children_cpu() - before)
                    print(f"  round {i + 1} {what:12s} {arm:6s}: {times[(what, arm)][-1]:7.2f} s wall, "
                          f"{cpu[(what, arm)][-1]:7.2f} s CPU", flush=True)
                    if arm == "mlflow":  # a figure of a run that was not recorded is not a measurement
                        _check_recorded(db, _n_runs(out))
        med = {k: statistics.median(v) for k, v in times.items()}
        med_cpu = {k: statistics.median(v) for k, v in cpu.items()}

        def line(what: str, label: str) -> tuple[float, float]:
            none, tracked = med[(what, "none")], med[(what, "mlflow")]
            print(f"{label}: baseline tracking=none {none:.2f} s, default MLflow {tracked:.2f} s "
                  f"(CPU {med_cpu[(what, 'none')]:.2f} -> {med_cpu[(what, 'mlflow')]:.2f} s)", end="")
            return none, tracked

        none, tracked = line("small", "small repro run")
        print(f" -> {tracked - none:+.2f} s (budget <= +3 s: {'met' if tracked - none <= 3 else 'NOT met'})")
        none, tracked = line("reproduction", "default config run (--quick)" if args.quick else
                             "make reproduce (multiverse small + paper_tables run)")
        ratio = tracked / none
        print(f" -> ratio {ratio:.3f}, {100 * (ratio - 1):+.1f} % (budget <= +10 %: {'met' if ratio <= 1.10 else 'NOT met'})")
        none, tracked = line("sweep", f"sweep of {args.jobs} jobs")
        per_job = (tracked - none) / args.jobs
        print(f" -> {per_job:+.2f} s per job (budget <= +0.3 s: {'met' if per_job <= 0.3 else 'NOT met'})")
        print(f"medians of {args.rounds} round(s); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
