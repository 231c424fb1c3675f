"""Benchmark: success rate and time per episode of each robot task, against a bare-stepping baseline.

Runs ``--episodes`` seeded episodes (default 20, seeds ``--seed ..``) of each task with the
scripted skills (``repro.robot.validation.run_benchmark``, the code ``repro robot`` runs), then
measures, in the same process and environments, the **baseline** "bare step loop": ``reset()``
followed by as many ``env.step(zeros)`` calls as the task's skill used on average. The ratio
skill / baseline is what the skills' own computation (sim-state reads, rotations) adds on top of
robosuite's physics and controller; both include the reset (the model is rebuilt at each reset).

Usage::

    .venv/bin/python benchmarks/robot_success.py [--episodes 20] [--seed 0] [--json out.json]

The machine's load average is printed before and after: timings on a shared machine vary.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def bare_step_seconds(env, *, steps: int, seeds: list[int]) -> float:
    """Mean wall time (s) of ``reset()`` + ``steps`` zero-action ``env.step`` calls over ``seeds``."""
    zero = np.zeros(env.action_dim)
    times = []
    saved = np.random.get_state()
    try:
        for seed in seeds:
            np.random.seed(seed)
            start = time.perf_counter()
            env.reset()
            for _ in range(steps):
                env.step(zero)
            times.append(time.perf_counter() - start)
    finally:
        np.random.set_state(saved)
    return float(np.mean(times))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="seeded episodes per task (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of each task's first episode")
    parser.add_argument("--baseline-episodes", type=int, default=5, help="episodes of the bare-step baseline")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)

    from repro.config import RobotConfig
    from repro.robot.tasks import TaskEnvs
    from repro.robot.validation import run_benchmark

    load_before = os.getloadavg()
    cfg = RobotConfig(episodes=args.episodes)
    start = time.perf_counter()
    result = run_benchmark(cfg, seed=args.seed)
    total = time.perf_counter() - start

    rows = []
    with TaskEnvs(cfg) as envs:
        for task, s in result["tasks"].items():
            steps = int(round(s["mean_steps"]))
            seeds = list(range(args.seed, args.seed + args.baseline_episodes))
            base = bare_step_seconds(envs.get(task), steps=steps, seeds=seeds)
            rows.append(
                {
                    "task": task, "env": s["env"], "successes": s["successes"], "episodes": s["episodes"],
                    "success_rate": s["success_rate"], "ci_low": s["ci_low"], "ci_high": s["ci_high"],
                    "mean_steps": s["mean_steps"], "seconds_per_episode": s["mean_seconds"],
                    "baseline_bare_step_seconds": base, "ratio_to_baseline": s["mean_seconds"] / base,
                    "steps_per_second": s["mean_steps"] / s["mean_seconds"],
                }
            )
    load_after = os.getloadavg()

    print(f"robot success benchmark: {args.episodes} episodes per task, seeds {args.seed}..{args.seed + args.episodes - 1}, "
          f"{os.cpu_count()} CPUs, load average {load_before[0]:.2f} before / {load_after[0]:.2f} after")
    print("baseline = reset + the same number of zero-action env.step calls in the same env "
          f"(mean of {args.baseline_episodes} episodes)")
    head = (f"{'task':<6} {'success':>8} {'rate':>7} {'95% CI':>13} {'steps':>6} {'s/episode':>10} "
            f"{'baseline s':>11} {'x base':>7} {'steps/s':>8}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['task']:<6} {r['successes']:>3}/{r['episodes']:<4} {100 * r['success_rate']:>6.1f}% "
              f"[{r['ci_low']:.2f}, {r['ci_high']:.2f}] {r['mean_steps']:>6.0f} {r['seconds_per_episode']:>10.2f} "
              f"{r['baseline_bare_step_seconds']:>11.2f} {r['ratio_to_baseline']:>7.2f} {r['steps_per_second']:>8.0f}")
    print(f"total time of the {len(rows) * args.episodes} skill episodes (incl. building the envs): {total:.1f} s")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"episodes": args.episodes, "seed": args.seed, "load_before": load_before,
                       "load_after": load_after, "total_seconds": total, "tasks": rows}, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
