"""The names of the files by which a run directory and a sweep directory are recognised.

Plain strings in a module that imports nothing, so that a command can tell what a directory
is before anything heavy loads (``repro report /tmp`` is refused at once).
:mod:`repro.run.manifest` says what each file holds and which files a run writes.
"""
from __future__ import annotations

__all__ = ["RESULTS_FILE", "JOB_FILE", "NOISE_CURVE_FILE", "SWEEP_FILE", "SUMMARY_FILE", "MULTIRUN_FILE", "MULTIVERSE_FILE"]

RESULTS_FILE = "results.json"
"""A run's results, written last: its presence means the run completed."""
JOB_FILE = "job.json"
"""The job record: status (running, ok, skipped, failed, killed), run key, pid, MLflow run."""
NOISE_CURVE_FILE = "noise_curve.json"
"""What a ``repro robot -m experiment=ablation_robot_noise`` sweep writes into its sweep directory."""
SWEEP_FILE = "sweep.json"
"""A sweep directory's record (sweep id, parent MLflow run), written by repro.app.sweep."""
SUMMARY_FILE = "summary.csv"
"""A sweep's table of jobs, one row per job (repro.app.sweep_summary)."""
MULTIRUN_FILE = "multirun.yaml"
"""Hydra's record of a multirun's config, in its sweep directory."""
MULTIVERSE_FILE = "multiverse.json"
"""What ``repro multiverse`` writes into its sweep directory: the worlds, their conditioning and the
verdicts across them (repro.app.multiverse)."""
