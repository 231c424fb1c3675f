"""Task success in simulation: the per-task benchmark (``repro robot``) and the end-to-end check.

:func:`run_benchmark` runs ``cfg.episodes`` seeded episodes of every task and summarises the
success rate per task with a Wilson 95 % interval. :func:`execute_predictions` takes the
recognition stage's per-video decisions, executes the task of the *recognised* gesture in a
fresh episode and scores the *intended* task, so a misrecognised gesture is a failed task.
:mod:`repro.robot.recognised` runs it on the default reproduction's small, seeded budget.

Both return plain dicts ready for JSON; every scalar metric sits in ``result["metrics"]``
(what the tracking stage logs).
"""
from __future__ import annotations

import logging
import zlib
from typing import Any

import numpy as np

from repro.config import RobotConfig
from repro.errors import ConfigError, DataError
from repro.progress import iterate
from repro.robot.tasks import ROBOT, TASK_ENVS, EpisodeResult, TaskEnvs, check_config, check_seed
from repro.evaluation.stats import proportion_interval

__all__ = ["episode_seed", "run_benchmark", "format_table", "execute_predictions", "PREDICTION_COLUMNS"]

log = logging.getLogger("repro.robot")

PREDICTION_COLUMNS = ("video_id", "split", "gesture", "predicted")



def _rate_metrics(prefix: str, successes: int, n: int) -> dict[str, float]:
    low, high = proportion_interval(successes, n)
    return {prefix: successes / n, f"{prefix}_ci_low": low, f"{prefix}_ci_high": high}


def episode_seed(seed: int, video_id: str) -> int:
    """Seed of the episode executed for one video: a stable hash of (seed, video_id).

    CRC-32 rather than ``hash()``: Python salts string hashes per process. Depending on the
    video id, not on its row, makes each video's episode independent of the table's order.
    """
    return zlib.crc32(f"{int(seed)}:{video_id}".encode())


def _progress(iterable, *, total: int, desc: str):
    # lines on a terminal or not, at most one per few seconds (repro.progress)
    return iterate(iterable, total=total, desc=desc, unit="episodes")


def run_benchmark(cfg: RobotConfig, *, seed: int) -> dict[str, Any]:
    """Run ``cfg.episodes`` episodes (seeds ``seed .. seed + episodes - 1``) of every task.

    Parameters
    ----------
    cfg : repro.config.RobotConfig
    seed : int
        Seed of each task's first episode.

    Returns
    -------
    dict
        ``{"robot", "seed", "episodes", "target_success_rate", "tasks": {task: summary},
        "metrics": {...}, "episode_table": [...]}``; a task summary holds ``successes``,
        ``episodes``, ``success_rate``, ``ci_low``, ``ci_high``, ``meets_target``,
        ``mean_steps``, ``mean_seconds``, ``max_steps`` (the budget) and ``env``. ``metrics``
        flattens them as ``robot_<task>_success_rate``, ``..._ci_low``, ``..._ci_high``,
        ``robot_<task>_mean_steps``, ``robot_<task>_seconds_per_episode``.
    """
    check_config(cfg)
    seed = check_seed(seed)
    check_seed(seed + cfg.episodes - 1)
    tasks: dict[str, dict] = {}
    metrics: dict[str, float] = {}
    table: list[dict] = []
    with TaskEnvs(cfg) as envs:
        for task in cfg.tasks:
            seeds = range(seed, seed + cfg.episodes)
            results: list[EpisodeResult] = [
                envs.run(task, seed=s) for s in _progress(seeds, total=cfg.episodes, desc=task)
            ]
            k, n = sum(r.success for r in results), len(results)
            low, high = proportion_interval(k, n)
            summary = {
                "env": TASK_ENVS[task],
                "successes": k,
                "episodes": n,
                "success_rate": k / n,
                "ci_low": low,
                "ci_high": high,
                "meets_target": k / n >= cfg.target_success_rate,
                "mean_steps": float(np.mean([r.steps for r in results])),
                "mean_seconds": float(np.mean([r.seconds for r in results])),
                "max_steps": getattr(cfg.max_steps, task),
                "failed_seeds": [r.seed for r in results if not r.success],
            }
            tasks[task] = summary
            metrics.update(_rate_metrics(f"robot_{task}_success_rate", k, n))
            metrics[f"robot_{task}_mean_steps"] = summary["mean_steps"]
            metrics[f"robot_{task}_seconds_per_episode"] = summary["mean_seconds"]
            table.extend(
                {"task": r.task, "seed": r.seed, "success": r.success, "steps": r.steps,
                 "seconds": r.seconds, **r.info}
                for r in results
            )
            log.info(
                "robot %-5s %2d/%d succeeded (%.0f %%, 95%% CI %.2f-%.2f), %.0f steps, %.2f s per episode",
                task, k, n, 100 * k / n, low, high, summary["mean_steps"], summary["mean_seconds"],
            )
    return {
        "robot": ROBOT,
        "seed": seed,
        "episodes": cfg.episodes,
        "target_success_rate": cfg.target_success_rate,
        "tasks": tasks,
        "metrics": metrics,
        "episode_table": table,
    }


def format_table(result: dict) -> str:
    """The success table of a :func:`run_benchmark` result, one row per task (plain text)."""
    head = f"{'task':<6} {'env':<12} {'success':>9} {'rate':>7} {'95% CI':>13} {'steps':>6} {'s/ep':>6}  target"
    lines = [head, "-" * len(head)]
    target = result["target_success_rate"]
    for task, s in result["tasks"].items():
        lines.append(
            f"{task:<6} {s['env']:<12} {s['successes']:>4}/{s['episodes']:<4} {100 * s['success_rate']:>6.1f}% "
            f"[{s['ci_low']:.2f}, {s['ci_high']:.2f}] {s['mean_steps']:>6.0f} {s['mean_seconds']:>6.2f}  "
            f"{'ok' if s['meets_target'] else 'BELOW'} (>= {100 * target:.0f}%)"
        )
    return "\n".join(lines)


def _check_predictions(predictions) -> "Any":
    import pandas as pd

    if not isinstance(predictions, pd.DataFrame):
        raise DataError(f"predictions must be a pandas DataFrame, got {type(predictions).__name__}")
    missing = [c for c in PREDICTION_COLUMNS if c not in predictions.columns]
    if missing:
        raise DataError(
            f"missing column(s) {missing}; expected {list(PREDICTION_COLUMNS)}", source="predictions"
        )
    if len(predictions) == 0:
        raise DataError("no videos to execute", source="predictions")
    frame = predictions.loc[:, list(PREDICTION_COLUMNS)].copy()
    for col in ("video_id", "split", "gesture"):
        if frame[col].isna().any():
            rows = list(frame.index[frame[col].isna()][:5])
            raise DataError(f"empty values in rows {rows}", source="predictions", field=col)
        frame[col] = frame[col].astype(str)
    dupes = frame["video_id"][frame["video_id"].duplicated()].unique()[:5]
    if len(dupes):
        raise DataError(f"duplicate video ids {list(dupes)}", source="predictions", field="video_id")
    bad = sorted(set(frame["gesture"]) - set(TASK_ENVS))
    if bad:
        raise DataError(f"unknown gesture(s) {bad}; tasks exist for {list(TASK_ENVS)}", source="predictions", field="gesture")
    # A missing prediction (NaN/None) means the recogniser made no decision: nothing runs.
    known = frame["predicted"].dropna().astype(str)
    bad = sorted(set(known) - set(TASK_ENVS))
    if bad:
        raise DataError(
            f"unknown predicted gesture(s) {bad}; tasks exist for {list(TASK_ENVS)} "
            "(leave a value empty for 'no decision')",
            source="predictions", field="predicted",
        )
    return frame


def execute_predictions(predictions, cfg: RobotConfig, *, seed: int) -> dict[str, Any]:
    """Execute each video's recognised gesture as a robot task and score the intended task.

    For every row a fresh episode of the **predicted** gesture's task runs (seed
    :func:`episode_seed` of ``seed`` and the video id; object poses from the noisy estimate
    of ``cfg.perception``, see :func:`repro.robot.tasks.pose_estimate`). The row's ``success`` is the
    **intended** (true) gesture's task success: the executed task's success when the
    prediction is right, False when it is wrong (the robot did something else) or missing
    (nothing was executed).

    Parameters
    ----------
    predictions : pandas.DataFrame
        One row per video with columns ``video_id`` (unique), ``split``, ``gesture`` (true
        gesture) and ``predicted`` (recognised gesture, or NaN/None for no decision).
        Gestures are among ``wave, pick, stack, push``.
    cfg : repro.config.RobotConfig
    seed : int
        Base seed of the episodes.

    Returns
    -------
    dict
        ``{"metrics": {...}, "videos": [...]}``. ``metrics`` holds scalars only:
        ``task_success_rate`` (+ ``_ci_low``/``_ci_high``, Wilson 95 %) over all videos and
        ``task_success_rate_<split>`` (+ bounds) per split, ``task_success_videos`` /
        ``task_success_videos_<split>`` (counts), ``executed_task_success_rate`` (success of
        the task actually executed, whatever was intended), ``robot_steps_per_episode`` and
        ``robot_seconds_per_episode``. ``videos`` has one dict per input row, in input order:
        ``video_id, split, gesture, predicted, task_executed, executed_success, success,
        seed, steps, seconds, perception_position_sd_m, perception_yaw_sd_deg, pose_error_m,
        pose_yaw_error_deg`` (``task_executed`` and the pose errors are None and steps 0 when
        nothing ran; see :func:`repro.robot.tasks.pose_estimate`).

    Raises
    ------
    repro.errors.DataError
        A column is missing, a video id repeats, or a gesture has no task.
    repro.errors.OptionalDependencyError
        robosuite is missing or broken.
    """
    frame = _check_predictions(predictions)
    check_config(cfg)
    seed = check_seed(seed)
    videos = _execute(frame, cfg, seed=seed)
    metrics = _prediction_metrics(videos)
    log.info(
        "robot: intended task succeeded for %d of %d videos (%.1f %%)",
        sum(v["success"] for v in videos), len(videos), 100 * metrics["task_success_rate"],
    )
    return {"metrics": metrics, "videos": videos}


def _execute(frame, cfg: RobotConfig, *, seed: int) -> list[dict]:
    """One record per row of a checked prediction frame (see :func:`execute_predictions`)."""
    videos: list[dict] = []
    with TaskEnvs(cfg) as envs:
        rows = frame.itertuples(index=False)
        for row in _progress(rows, total=len(frame), desc="robot"):
            predicted = None if _is_missing(row.predicted) else str(row.predicted)
            record = {
                "video_id": row.video_id, "split": row.split, "gesture": row.gesture,
                "predicted": predicted, "task_executed": predicted, "executed_success": False,
                "success": False, "seed": episode_seed(seed, row.video_id), "steps": 0, "seconds": 0.0,
                # the perception error of the episode (None when nothing ran)
                "perception_position_sd_m": float(cfg.perception.position_sd),
                "perception_yaw_sd_deg": float(cfg.perception.yaw_sd_deg),
                "pose_error_m": None, "pose_yaw_error_deg": None,
            }
            if predicted is not None:
                result = envs.run(predicted, seed=record["seed"])
                record.update(
                    executed_success=result.success,
                    success=bool(result.success and predicted == row.gesture),
                    steps=result.steps,
                    seconds=result.seconds,
                    pose_error_m=result.info["pose_error_m"],
                    pose_yaw_error_deg=result.info["pose_yaw_error_deg"],
                )
            videos.append(record)
    return videos


def _is_missing(value) -> bool:
    import pandas as pd

    return value is None or bool(pd.isna(value))


def _prediction_metrics(videos: list[dict]) -> dict[str, float]:
    n = len(videos)
    k = sum(v["success"] for v in videos)
    metrics = _rate_metrics("task_success_rate", k, n)
    metrics["task_success_videos"] = n
    metrics["task_success_count"] = k
    for split in dict.fromkeys(v["split"] for v in videos):  # first-seen order
        rows = [v for v in videos if v["split"] == split]
        metrics.update(_rate_metrics(f"task_success_rate_{split}", sum(v["success"] for v in rows), len(rows)))
        metrics[f"task_success_videos_{split}"] = len(rows)
    ran = [v for v in videos if v["task_executed"] is not None]
    if ran:
        metrics.update(_rate_metrics("executed_task_success_rate", sum(v["executed_success"] for v in ran), len(ran)))
        metrics["robot_steps_per_episode"] = float(np.mean([v["steps"] for v in ran]))
        metrics["robot_seconds_per_episode"] = float(np.mean([v["seconds"] for v in ran]))
    return metrics
