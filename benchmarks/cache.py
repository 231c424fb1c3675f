"""Stage cache: cached vs cold rerun of the default run: `python benchmarks/cache.py`.

Baseline, measured in the same run: the **cold** run -- the default ``repro run`` pipeline with
an empty stage cache (so it computes every stage and also pays for filling the cache).

Printed (medians of ``--repeats`` repetitions, each cold repetition with a new empty cache):

1. in-process ``run_pipeline``: cached rerun / cold run (target: at most 0.10);
2. a voting-rule ablation (data, features and fitted GMM from the cache; evaluation recomputed)
   / cold run;
3. the whole command, ``repro run tracking=none`` in a subprocess: cached / cold. This ratio
   includes the interpreter and Hydra start-up (about 1.5 s here) that no cache can remove;
   it is printed so the in-process figure is not mistaken for the command's;
4. the code versions a run keys its stages with (every stage's import graph and the whole
   package's, :mod:`repro.store.cache_keys`), computed once from scratch / the cached rerun.
"""
from __future__ import annotations

import argparse
import logging
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _subprocess_timing import REPRO, timed_run

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    logging.disable(logging.INFO)
    from conftest import compose  # composes real configs from conf/, as the CLI does

    from repro.store.cache import StageCache
    from repro.run.pipeline import run_pipeline

    cfg = compose("run", [])
    vote = compose("run", ["voting=sum_log_prob"])
    with tempfile.TemporaryDirectory(prefix="repro-cache-bench-") as d:
        tmp = Path(d)
        run_pipeline(cfg, tmp / "warmup")  # imports and first-call costs out of the way
        cold, cached, ablation = [], [], []
        for i in range(args.repeats):
            root = tmp / f"cache{i}"
            t = time.perf_counter()
            run_pipeline(cfg, tmp / f"cold{i}", cache=StageCache(root))
            cold.append(time.perf_counter() - t)
            t = time.perf_counter()
            res = run_pipeline(cfg, tmp / f"cached{i}", cache=StageCache(root))
            cached.append(time.perf_counter() - t)
            assert all(s["hit"] for s in res["cache"].values()), res["cache"]
            t = time.perf_counter()
            res = run_pipeline(vote, tmp / f"vote{i}", cache=StageCache(root))
            ablation.append(time.perf_counter() - t)
            assert res["cache"]["model"]["hit"] and not res["cache"]["evaluation"]["hit"]
        c, h, a = statistics.median(cold), statistics.median(cached), statistics.median(ablation)
        print(f"in-process run_pipeline, default data, median of {args.repeats}:")
        print(f"  baseline, cold (empty cache) : {c:.3f} s")
        print(f"  cached rerun                 : {h:.3f} s   ratio {h / c:.3f}   target <= 0.10: "
              f"{'met' if h / c <= 0.10 else 'NOT met'}")
        print(f"  voting ablation (GMM cached) : {a:.3f} s   ratio {a / c:.3f}")
        versions = _code_version_cost(args.repeats)
        print(f"  code versions ({versions['n']} module sets), computed once from scratch: "
              f"{1000 * versions['wall']:.1f} ms wall, {1000 * versions['cpu']:.1f} ms CPU   "
              f"ratio to the cached rerun {versions['wall'] / h:.3f}")

        env = {**os.environ, "REPRO_CACHE_DIR": str(tmp / "cli-cache")}
        walls = {"cold": [], "cached": []}
        for i in range(max(2, args.repeats // 2)):
            for kind in ("cold", "cached"):
                if kind == "cold":
                    env["REPRO_CACHE_DIR"] = str(tmp / f"cli-cache{i}")
                walls[kind].append(timed_run([REPRO, "run", "tracking=none", f"hydra.run.dir={tmp / f'cli-{kind}{i}'}"],
                                             env=env))
        wc, wh = statistics.median(walls["cold"]), statistics.median(walls["cached"])
        print(f"whole command `repro run tracking=none`, median of {len(walls['cold'])}:")
        print(f"  baseline, cold               : {wc:.2f} s")
        print(f"  cached rerun                 : {wh:.2f} s   ratio {wh / wc:.3f} (start-up included)")


def _code_version_cost(repeats: int) -> dict:
    """Median time to compute, in a fresh graph, every code version this process's runs used."""
    from repro.store import cache_keys

    used = list(cache_keys._code_versions)
    wall, cpu = [], []
    for _ in range(repeats):
        cache_keys._code_versions.clear()
        cache_keys._graph = None
        cache_keys._library_versions.cache_clear()
        w, c = time.perf_counter(), time.process_time()
        for modules in used:
            cache_keys.code_version(modules)
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return {"n": len(used), "wall": statistics.median(wall), "cpu": statistics.median(cpu)}


if __name__ == "__main__":
    main()
