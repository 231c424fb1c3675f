"""Cost of a multiverse per world-cell, and its design's wall time: `python benchmarks/multiverse.py`.

``repro multiverse name=NAME`` (default ``small``: 8 worlds x 10 seeds) with an empty stage cache,
``tracking=none``, on the joblib launcher (2 workers) or ``--slurm`` (the local SLURM cluster).

Baseline, measured in the same run: ONE world -- the same protocol as a plain ``repro run`` of
``--seeds`` seeds (the multiverse's run overrides, the generator's defaults), no sweep.

Printed:

1. the baseline's seconds per world-cell (one world, one replicate seed);
2. the multiverse's wall time and its cost per world-cell (wall / (worlds run x seeds)), and the
   ratio of the two (below 1: the launcher's parallelism pays for the sweep's overhead);
3. the projected wall time of the full design (``conf/multiverse/paper.yaml``: worlds x seeds) at
   the measured cost per world-cell.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPRO = Path(sys.executable).with_name("repro")


def _run(args: list[str], env: dict) -> float:
    start = time.perf_counter()
    proc = subprocess.run([str(REPRO), *args], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"repro {' '.join(args[:3])} ... failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return wall


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--name", default="small", help="conf/multiverse/NAME.yaml (default small)")
    parser.add_argument("--slurm", action="store_true", help="run the worlds on the local SLURM cluster")
    parser.add_argument("extra", nargs="*", help="further overrides for both (e.g. data.synth.n_frames=60)")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(ROOT / "src"))
    from repro.app.multiverse import load_multiverse

    cfg, full = load_multiverse(args.name), load_multiverse("paper")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / "cache")}
        one = _run(["run", *cfg.run_overrides, f"seed={cfg.seed}", f"eval.n_seeds={cfg.n_seeds}", "tracking=none",
                    f"hydra.run.dir={tmp / 'one'}", *args.extra], env)
        env["REPRO_CACHE_DIR"] = str(tmp / "cache-mv")  # empty: no world reuses the baseline's data
        launcher = ["hydra/launcher=slurm"] if args.slurm else []
        wall = _run(["multiverse", f"name={args.name}", "tracking=none", f"hydra.sweep.dir={tmp / 'mv'}",
                     *launcher, *args.extra], env)
        record = json.loads((tmp / "mv" / "multiverse.json").read_text())
    n_run = record["counts"]["run"]
    base_cell = one / cfg.n_seeds
    cell = wall / (n_run * cfg.n_seeds)
    where = "local SLURM" if args.slurm else "joblib, 2 workers"
    print(f"baseline: one world x {cfg.n_seeds} seeds (repro run): {one:.1f} s = {base_cell:.2f} s per world-cell")
    print(f"multiverse {args.name} ({where}): {n_run} worlds run ({record['counts']['screened_out']} screened out) x "
          f"{cfg.n_seeds} seeds in {wall:.1f} s = {cell:.2f} s per world-cell; ratio to the baseline {cell / base_cell:.2f}")
    print(f"  in the jobs: median {record['cost']['seconds_per_world_cell_median']} s per world-cell "
          f"({record['cost']['cells_timed']} worlds timed); {record['counts']['accepted']} worlds accepted")
    cells = full.n_worlds * full.n_seeds
    print(f"projected full design (paper: {full.n_worlds} worlds x {full.n_seeds} seeds = {cells} cells) at "
          f"{cell:.2f} s per cell: {cells * cell / 60:.1f} min ({where})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
