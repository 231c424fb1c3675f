"""Benchmark: cost of the default reproduction's robot stage, and the command latency.

Fits the paper's protocol (``experiment=paper_tables``: 80 training videos, 8 test videos) and
then measures, in the same process:

1. **baseline** -- the recognition itself: ``fit_experiment`` (data, features, GMM fit, vote;
   cache off), the cost every ``repro run`` pays;
2. **robot stage** -- ``import repro.robot`` plus
   ``repro.robot.recognised.execute_recognised(predictions, cfg.robot, seed=cfg.seed)`` with the
   default budget (``robot.per_task`` recognised test clips per gesture): environment
   construction, robosuite's numba warm-up and the episodes. The ratio stage / baseline is printed.
   ``--cold-numba`` points ``NUMBA_CACHE_DIR`` at an empty directory first, so robosuite's
   controller kernels are compiled as in a fresh clone's first ``make reproduce``;
3. **latency** -- ``repro.robot.latency.command_latency`` on the test clips: end of a clip ->
   first command handed to the arm (features + normalisation + GMM + vote + task dispatch).

Usage::

    .venv/bin/python benchmarks/robot_stage.py [--per-task 2] [--cold-numba] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _compose(overrides: list[str]):
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from repro.config import register

    register()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(config_name="run", overrides=overrides)
    return OmegaConf.to_object(cfg)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-task", type=int, default=None, help="clips per gesture (default robot.per_task)")
    parser.add_argument("--cold-numba", action="store_true", help="empty NUMBA_CACHE_DIR: compile as a fresh clone")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per latency stage (fastest kept)")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    if args.cold_numba:
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="numba-cold-")

    import pandas as pd

    from repro.run.pipeline import fit_experiment

    load_before = os.getloadavg()
    cfg = _compose(["experiment=paper_tables", "tracking=none", "cache.enabled=false"])
    start = time.perf_counter()
    exp = fit_experiment(cfg)
    baseline = time.perf_counter() - start
    meta = exp.meta
    predictions = pd.DataFrame({"video_id": meta["video_id"].astype(str), "split": meta["split"].astype(str),
                                "gesture": meta["gesture"].astype(str), "predicted": exp.predicted.astype(str)})

    start = time.perf_counter()
    import repro.robot  # noqa: F401  (robosuite import, counted: a first run pays it)
    from repro.robot.latency import command_latency
    from repro.robot.recognised import execute_recognised

    result = execute_recognised(predictions, cfg.robot, seed=cfg.seed, per_task=args.per_task)
    stage = time.perf_counter() - start

    test = exp.mask("test")
    start = time.perf_counter()
    latency = command_latency(exp.loaded.data.landmarks[test], classifier=exp.classifier,
                              normaliser=exp.normaliser, extractor=exp.extractor, robot_cfg=cfg.robot,
                              seed=cfg.seed, repeats=args.repeats)
    latency_cost = time.perf_counter() - start
    load_after = os.getloadavg()

    b = result["budget"]
    print(f"robot stage benchmark: {os.cpu_count()} CPUs, load average {load_before[0]:.2f} before / "
          f"{load_after[0]:.2f} after, numba cache {'cold (empty)' if args.cold_numba else 'warm'}")
    print(f"baseline = fit_experiment of experiment=paper_tables (cache off): {baseline:.2f} s")
    print(f"robot stage = import repro.robot + execute_recognised, {b['per_task']} clips per task, "
          f"{b['episodes']} episodes: {stage:.2f} s ({stage / baseline:.1f} x baseline)")
    episodes = sum(v["seconds"] for v in result["videos"])
    print(f"  of which episodes (reset + skill): {episodes:.2f} s; environments, numba warm-up, import: "
          f"{stage - episodes:.2f} s")
    print(f"{'task':<6} {'clips':>5} {'success':>8} {'95% CI':>13} {'executed ok':>11} {'steps':>6} {'s/ep':>6}")
    for task, t in result["tasks"].items():
        ci = "-" if t["ci_low"] is None else f"[{t['ci_low']:.2f}, {t['ci_high']:.2f}]"
        sec = "-" if t["seconds_per_episode"] is None else f"{t['seconds_per_episode']:.2f}"
        steps = "-" if t["steps_per_episode"] is None else f"{t['steps_per_episode']:.0f}"
        print(f"{task:<6} {t['clips']:>5} {t['successes']:>4}/{t['clips']:<3} {ci:>13} {t['executed_successes']:>11} "
              f"{steps:>6} {sec:>6}")
    conf = result["confusion"]
    print("intended (rows) x executed (columns):", " ".join(conf["columns"]))
    for label, row in zip(conf["labels"], conf["counts"]):
        print(f"  {label:<6} {row}")
    r, d, f, tot = (latency[k] for k in ("recognition_seconds", "dispatch_seconds", "first_step_seconds", "total_seconds"))
    print(f"latency over {latency['clips']} test clips (fastest of {latency['repeats']} per clip; median / max; "
          f"measuring it took {latency_cost:.2f} s):")
    print(f"  recognition (features + normalisation + GMM + vote): {1e3 * r['median']:.2f} / {1e3 * r['max']:.2f} ms")
    print(f"  task dispatch (skill lookup, pose estimate, first action): {1e3 * d['median']:.2f} / {1e3 * d['max']:.2f} ms")
    print(f"  end of clip -> first command to the arm: {1e3 * tot['median']:.2f} / {1e3 * tot['max']:.2f} ms")
    print(f"  (the first control step itself: {1e3 * f['median']:.2f} / {1e3 * f['max']:.2f} ms)")
    if args.json:
        out = {"baseline_seconds": baseline, "stage_seconds": stage, "episode_seconds": episodes,
               "latency_measurement_seconds": latency_cost,
               "cold_numba": args.cold_numba,
               "load_before": load_before, "load_after": load_after,
               "result": {k: v for k, v in result.items() if k != "videos"}, "latency": latency}
        Path(args.json).write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
