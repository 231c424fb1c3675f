"""One bad frame index must not cost memory or time: `python benchmarks/bad_input.py`.

Issue 11, defect 4: one row with ``frame=300000`` in a 1.6 MB table once cost 13.2 GB and
2 min 53 s; ``frame=10**9`` ended in a numpy MemoryError. The targets: both end with one line in
under 5 s, with peak memory under 500 MB.

Baseline, measured in the same run: ``repro run data=landmarks tracking=none`` on the **same
table without the bad row**, a complete run. Printed (medians of ``--repeats``): wall time and
peak resident memory of each command (the child's own rusage), and bad / baseline. The wall time
includes the interpreter and Hydra start-up, which dominates both.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

TARGET_S = 5.0
TARGET_MB = 500.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    # The probe tables and the measured subprocess are the bad-input tests' own.
    from test_bad_input import _csv, _megabyte_table, _with_frame, run_repro

    from repro.data.table import to_long
    from repro.synth import GeneratorConfig, SplitPlan, generate

    cfg = GeneratorConfig(n_frames=40, splits=SplitPlan(
        train_persons=2, train_videos_per_gesture=2, test_persons=1, test_videos_per_gesture=1, people_persons=1,
        people_gestures_per_person=4))
    long = to_long(generate(cfg, seed=7)).dropna(subset=["x"]).reset_index(drop=True)
    with tempfile.TemporaryDirectory(prefix="repro-bad-input-bench-") as d:
        tmp = Path(d)
        tables = {
            "baseline (no bad row)": _csv(_megabyte_table(long), tmp / "ok.csv"),
            "frame=300000": _csv(_with_frame(long, 300_000), tmp / "f300k.csv"),
            "frame=10**9": _csv(_with_frame(long, 10**9), tmp / "f1e9.csv"),
        }
        size = tables["frame=300000"].stat().st_size / 1e6
        walls: dict[str, list[float]] = {k: [] for k in tables}
        rss: dict[str, list[float]] = {k: [] for k in tables}
        for i in range(args.repeats):
            for name, path in tables.items():
                t = time.perf_counter()
                out = run_repro("run", "data=landmarks", f"data.path={path}", "tracking=none",
                                f"hydra.run.dir={tmp / f'run{i}-{path.stem}'}",
                                env={"REPRO_CACHE_DIR": str(tmp / f"cache{i}-{path.stem}")})
                walls[name].append(time.perf_counter() - t)
                rss[name].append(out.max_rss_mb)
                expected = 0 if path.stem == "ok" else 2
                if out.returncode != expected:
                    sys.exit(f"{name}: exit {out.returncode}, expected {expected}\n{out.stderr[-3000:]}")
        base_t = statistics.median(walls["baseline (no bad row)"])
        base_m = statistics.median(rss["baseline (no bad row)"])
        print(f"`repro run data=landmarks tracking=none` on a {size:.1f} MB table, median of {args.repeats}:")
        for name in tables:
            w, m = statistics.median(walls[name]), statistics.median(rss[name])
            verdict = "" if name.startswith("baseline") else (
                f"   target < {TARGET_S:g} s and < {TARGET_MB:g} MB: "
                f"{'met' if w < TARGET_S and m < TARGET_MB else 'NOT met'}")
            print(f"  {name:<22}: {w:5.2f} s (x{w / base_t:.2f})  peak {m:5.0f} MB (x{m / base_m:.2f}){verdict}")


if __name__ == "__main__":
    main()
