"""Perception-error ablation: task success rate against the sd of the object-pose estimate.

``repro robot -m experiment=ablation_robot_noise`` runs ``repro robot`` once per position-noise
level (conf/experiment/ablation_robot_noise.yaml); every job's robot.json holds one record per
episode with its ``perception_position_sd_m``. :func:`noise_curve` turns such records into the
success rate per task and noise level with Wilson 95 % intervals and says where each task
collapses; :class:`NoiseCurveCallback` writes that to ``noise_curve.json`` in the sweep
directory when the multirun ends, and :func:`load_episode_records` reads a sweep directory
again (``python -m repro.app.robot_ablation <sweep dir>`` prints the table).
"""
from __future__ import annotations

import json
import logging
import sys
from pathlib import Path
from typing import Any, Iterable, Mapping

from hydra.experimental.callback import Callback

from repro.errors import DataError
from repro.run.manifest import NOISE_CURVE_FILE, ROBOT_FILE
from repro.evaluation.stats import proportion_interval

__all__ = [
    "COLLAPSE_RATE", "NOISE_KEY", "noise_curve", "format_noise_table", "load_episode_records",
    "NoiseCurveCallback",
]

log = logging.getLogger("repro.robot")

COLLAPSE_RATE = 0.5
"""A task *collapses* at the smallest noise level whose success rate is below this (see
:func:`noise_curve`)."""

NOISE_KEY = "perception_position_sd_m"
"""Record field holding an episode's position-noise sd (written by
:func:`repro.robot.tasks.pose_estimate`)."""


def noise_curve(records: Iterable[Mapping[str, Any]], *, collapse_rate: float = COLLAPSE_RATE) -> dict[str, Any]:
    """Success rate per task and position-noise level, with Wilson 95 % intervals.

    **Collapse.** A task collapses at the smallest measured noise level whose success rate is
    strictly below ``collapse_rate`` (default 0.5: the arm fails more often than it succeeds).
    ``collapse_sd_m`` is None when no measured level is below it; that says nothing about
    levels beyond the largest one measured. ``collapse_certain`` adds whether the Wilson upper
    bound at that level is below ``collapse_rate`` too (the collapse is not a small-sample
    accident).

    Parameters
    ----------
    records : iterable of mapping
        One per episode with :data:`NOISE_KEY` (float, m) and either ``task`` + ``success``
        (the ``episode_table`` of robot.json) or ``task_executed`` + ``executed_success`` (the
        ``videos`` of :func:`repro.robot.validation.execute_predictions`: the executed task's
        own success, since the noise acts on the skill; videos with nothing executed are skipped).
    collapse_rate : float
        In (0, 1].

    Returns
    -------
    dict
        ``{"collapse_rate", "levels_m": sorted noise levels, "tasks": {task: {"levels": [{"sd_m",
        "episodes", "successes", "success_rate", "ci_low", "ci_high"}, ...], "collapse_sd_m",
        "collapse_certain"}}}``; tasks in first-seen order, levels ascending.

    Raises
    ------
    repro.errors.DataError
        No records, or a record without a task, a boolean success or a finite noise level.
    """
    if not 0.0 < collapse_rate <= 1.0:
        raise DataError(f"collapse_rate must be in (0, 1], got {collapse_rate}")
    counts: dict[str, dict[float, list[int]]] = {}
    for i, rec in enumerate(records):
        if "task" in rec:
            task, success = rec["task"], rec.get("success")
        elif "task_executed" in rec:
            task, success = rec["task_executed"], rec.get("executed_success")
            if task is None:
                continue  # nothing was executed for this video: no episode
        else:
            task, success = None, None
        sd = rec.get(NOISE_KEY)
        if not isinstance(task, str) or not isinstance(success, bool):
            raise DataError(f"record {i}: expected a 'task' name and a boolean 'success', got {dict(rec)!r:.120}")
        if isinstance(sd, bool) or not isinstance(sd, (int, float)) or not 0.0 <= sd < float("inf"):
            raise DataError(f"record {i} ({task}): expected a finite noise level '{NOISE_KEY}' >= 0, got {sd!r}")
        k_n = counts.setdefault(task, {}).setdefault(float(sd), [0, 0])
        k_n[0] += success
        k_n[1] += 1
    if not counts:
        raise DataError("no episode records to summarise")
    tasks: dict[str, dict] = {}
    for task, by_level in counts.items():
        levels = []
        for sd in sorted(by_level):
            k, n = by_level[sd]
            low, high = proportion_interval(k, n)
            levels.append({"sd_m": sd, "episodes": n, "successes": k, "success_rate": k / n,
                           "ci_low": low, "ci_high": high})
        collapsed = next((lv for lv in levels if lv["success_rate"] < collapse_rate), None)
        tasks[task] = {
            "levels": levels,
            "collapse_sd_m": None if collapsed is None else collapsed["sd_m"],
            "collapse_certain": bool(collapsed is not None and collapsed["ci_high"] < collapse_rate),
        }
    all_levels = sorted({sd for by_level in counts.values() for sd in by_level})
    return {"collapse_rate": collapse_rate, "levels_m": all_levels, "tasks": tasks}


def format_noise_table(curve: Mapping[str, Any]) -> str:
    """Plain-text table of a :func:`noise_curve` result: one row per task, one column per level."""
    levels = curve["levels_m"]
    head = f"{'task':<6} " + " ".join(f"{f'{1000 * sd:g} mm':>22}" for sd in levels) + "  collapses at"
    lines = [head, "-" * len(head)]
    for task, t in curve["tasks"].items():
        by_sd = {lv["sd_m"]: lv for lv in t["levels"]}
        cells = []
        for sd in levels:
            lv = by_sd.get(sd)
            cells.append(f"{'-':>22}" if lv is None else
                         f"{lv['successes']:>3}/{lv['episodes']:<3} [{lv['ci_low']:.2f}, {lv['ci_high']:.2f}]".rjust(22))
        where = (f"none up to {1000 * t['levels'][-1]['sd_m']:g} mm" if t["collapse_sd_m"] is None
                 else f"{1000 * t['collapse_sd_m']:g} mm")
        lines.append(f"{task:<6} " + " ".join(cells) + f"  {where}")
    lines.append(f"collapse: success rate < {curve['collapse_rate']:g} (Wilson 95 % intervals in brackets)")
    return "\n".join(lines)


def load_episode_records(sweep_dir: str | Path) -> list[dict]:
    """Episode records of every job of a ``repro robot -m`` sweep (``<sweep_dir>/*/robot.json``).

    Raises
    ------
    repro.errors.DataError
        No robot.json under ``sweep_dir``, or one that is not a complete robot.json (names the file).
    """
    sweep_dir = Path(sweep_dir)
    files = sorted(sweep_dir.glob(f"*/{ROBOT_FILE}"), key=lambda p: (len(p.parent.name), p.parent.name))
    if not files:
        raise DataError(f"no */robot.json under {sweep_dir} (a `repro robot -m` sweep directory expected)")
    records: list[dict] = []
    for path in files:
        try:
            table = json.loads(path.read_text())["episode_table"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise DataError(f"{path}: not a complete robot.json with an 'episode_table' ({type(exc).__name__}: {exc})") from None
        if not isinstance(table, list):
            raise DataError(f"{path}: 'episode_table' must be a list of episode records")
        records.extend(table)
    return records


class NoiseCurveCallback(Callback):
    """Hydra callback: at the end of a ``repro robot`` multirun, write ``noise_curve.json``.

    Registered by conf/experiment/ablation_robot_noise.yaml (``hydra.callbacks``). A sweep
    whose jobs all failed writes nothing and logs why; it never raises out of Hydra.
    """

    def __init__(self, *, collapse_rate: float = COLLAPSE_RATE):
        self.collapse_rate = float(collapse_rate)

    def on_multirun_end(self, config, **kwargs) -> None:
        from repro.store.atomic import write_json_atomic

        sweep_dir = Path(config.hydra.sweep.dir)
        try:
            curve = noise_curve(load_episode_records(sweep_dir), collapse_rate=self.collapse_rate)
        except DataError as exc:
            log.warning("robot noise ablation: no noise_curve.json (%s)", exc)
            return
        write_json_atomic(curve, sweep_dir / NOISE_CURVE_FILE)
        print(format_noise_table(curve))
        log.info("wrote %s", sweep_dir / NOISE_CURVE_FILE)


def main(argv: list[str] | None = None) -> int:
    """``python -m repro.app.robot_ablation SWEEP_DIR``: print the noise table of a finished sweep."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m repro.app.robot_ablation SWEEP_DIR", file=sys.stderr)
        return 2
    try:
        curve = noise_curve(load_episode_records(argv[0]))
    except DataError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_noise_table(curve))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
