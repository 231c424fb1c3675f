"""Cost of a multiverse per world-cell, and its design's wall time: `python benchmarks/multiverse.py`.

``repro multiverse name=NAME`` (default ``small``: 8 worlds x 10 seeds) with an empty stage cache,
``tracking=none``, on the joblib launcher (2 workers) or ``--slurm`` (the local SLURM cluster).

Baseline, measured in the same run: ONE world -- the same protocol as a plain ``repro run`` of
``--seeds`` seeds (the multiverse's run overrides, the generator's defaults), no sweep.

Printed (the 1-minute load average with each figure: the machine may be shared):

1. the baseline's seconds per world-cell (one world, one replicate seed), run in this process's
   machine (never on SLURM);
2. the multiverse's wall time and its wall per world-cell (wall / (worlds run x seeds): the
   sweep's fixed cost -- start-up, launch, conditioning -- spread over the cells), the ratio of
   the two (below 1: the launcher's parallelism pays for the sweep's overhead), and the jobs' own
   median seconds per world-cell (``multiverse.json`` ``cost``);
3. the full design's (``conf/multiverse/paper.yaml``: worlds x seeds) wall time: **measured**
   when ``--name paper`` ran it, otherwise **projected** from the wall per world-cell above
   (labelled so; every world counted, though screening runs fewer) -- beside the wall time the
   committed sample's record states for its own run (``reports/paper_tables/run/multiverse.json``,
   another run on another load, labelled with that file).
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
    load = f"load average {os.getloadavg()[0]:.1f}"
    print(f"baseline: one world x {cfg.n_seeds} seeds (repro run, on this machine): {one:.1f} s = "
          f"{base_cell:.2f} s per world-cell")
    print(f"multiverse {args.name} ({where}): {n_run} worlds run ({record['counts']['screened_out']} screened out) x "
          f"{cfg.n_seeds} seeds in {wall:.1f} s wall = {cell:.2f} s wall per world-cell (fixed costs included); "
          f"ratio to the baseline {cell / base_cell:.2f}; {load}")
    print(f"  in the jobs: median {record['cost']['seconds_per_world_cell_median']} s per world-cell "
          f"({record['cost']['cells_timed']} worlds timed); {record['counts']['accepted']} worlds accepted")
    cells = full.n_worlds * full.n_seeds
    # the full design only when it ran as declared (a multiverse.* override would make it another design)
    if args.name == "paper" and not any(e.startswith("multiverse.") for e in args.extra):
        print(f"full design (paper: {full.n_worlds} worlds x {full.n_seeds} seeds), measured ({where}): "
              f"{wall / 60:.1f} min wall")
    else:
        print(f"full design (paper: {full.n_worlds} worlds x {full.n_seeds} seeds = {cells} cells), PROJECTED (not "
              f"run) at {cell:.2f} s wall per cell: {cells * cell / 60:.1f} min ({where})")
    sample = ROOT / "reports" / "paper_tables" / "run" / "multiverse.json"
    if sample.is_file():
        stated = json.loads(sample.read_text())
        if stated.get("name") == "paper" and (stated.get("cost") or {}).get("sweep_wall_s") is not None:
            print(f"  the committed sample's record ({sample.relative_to(ROOT)}, its own run): full design "
                  f"{stated['cost']['sweep_wall_s'] / 60:.1f} min wall, "
                  f"{stated['cost']['seconds_per_world_cell_median']} s per world-cell in the jobs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
