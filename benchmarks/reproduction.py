"""The 20-seed reproduction vs one seed: `python benchmarks/reproduction.py`.

Baseline, measured in the same run: the **single-seed** default reproduction, i.e. the command
`make reproduce` runs (``repro run experiment=paper_tables``) with ``eval.n_seeds=1`` -- what the
default reproduction was before it became a set of seeds. Both are whole commands in a
subprocess (interpreter, Hydra, imports, the detection probe when its clip is there, the robot
stage when the preset enables it), each with a new empty stage cache and ``tracking=none``, run
in alternation so load changes hit both. Target: the 20-seed run takes at most 2x the baseline.

Printed: median wall seconds of each and their ratio, and the machine's load average.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

ROOT = Path(__file__).resolve().parents[1]


def _run(n_seeds: int, extra: list[str]) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [REPRO, "run", "experiment=paper_tables", f"eval.n_seeds={n_seeds}", "tracking=none",
               f"cache.dir={tmp}/cache", f"hydra.run.dir={tmp}/run", *extra]
        return timed_run(cmd, cwd=ROOT)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("overrides", nargs="*", help="extra overrides for both runs")
    args = parser.parse_args()
    one, many = [], []
    for _ in range(args.repeats):
        one.append(_run(1, args.overrides))
        many.append(_run(args.seeds, args.overrides))
    a, b = statistics.median(one), statistics.median(many)
    print(f"single seed (baseline): {a:.1f} s  (runs: {', '.join(f'{x:.1f}' for x in one)})")
    print(f"{args.seeds} seeds:             {b:.1f} s  (runs: {', '.join(f'{x:.1f}' for x in many)})")
    print(f"ratio {args.seeds} seeds / single seed: {b / a:.2f}  (target <= 2.0); load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
