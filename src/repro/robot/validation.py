"""Task success in simulation: the per-task benchmark (``repro robot``) and the end-to-end check.

:func:`run_benchmark` runs ``cfg.episodes`` seeded episodes of every task and summarises the
success rate per task with a Wilson 95 % interval. :func:`execute_predictions` takes the
recognition stage's per-video decisions, executes the task of the *recognised* gesture in a
fresh episode and scores the *intended* task, so a misrecognised gesture is a failed task.
:func:`execute_recognised` does the same for a small, seeded selection of test clips per task
(the default reproduction's budget) and adds the per-task summary and the intended-vs-executed
confusion; :func:`recognised_cache_config` is the content its result depends on.

Both return plain dicts ready for JSON; every scalar metric sits in ``result["metrics"]``
(what the tracking stage logs).
"""
from __future__ import annotations

import logging
import zlib
from typing import Any

import numpy as np

from repro.config import RobotConfig, as_plain
from repro.errors import ConfigError, DataError
from repro.robot.tasks import ROBOT, TASK_ENVS, EpisodeResult, TaskEnvs, check_config, check_seed
from repro.stats import proportion_interval

__all__ = [
    "episode_seed", "run_benchmark", "format_table", "execute_predictions", "execute_recognised",
    "select_clips", "recognised_cache_config", "PREDICTION_COLUMNS", "RECOGNISED_SPLITS", "NOT_EXECUTED",
]

log = logging.getLogger("repro.robot")

PREDICTION_COLUMNS = ("video_id", "split", "gesture", "predicted")

RECOGNISED_SPLITS = ("test",)
"""Splits :func:`execute_recognised` draws its clips from by default (the paper's test videos)."""

NOT_EXECUTED = "none"
"""Confusion column of clips for which the recogniser made no decision (nothing ran)."""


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
    from tqdm import tqdm

    # disable=None: a bar on an interactive stderr only, nothing in logs or captured output.
    return tqdm(iterable, total=total, desc=desc, unit="ep", disable=None, leave=False)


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


# ------------------------------------------------------------- the default reproduction's budget


def select_clips(predictions, *, seed: int, per_task: int, splits=RECOGNISED_SPLITS):
    """The clips :func:`execute_recognised` runs: up to ``per_task`` per true gesture.

    Among the rows of ``splits``, each gesture's clips are ordered by :func:`episode_seed` of
    ``(seed, video_id)`` (ties by video id) and the first ``per_task`` taken: a seeded choice
    that does not depend on the table's row order nor on what was recognised, so
    misrecognised clips are as likely to be chosen as correct ones.

    Parameters
    ----------
    predictions : pandas.DataFrame
        Columns :data:`PREDICTION_COLUMNS` (see :func:`execute_predictions`).
    seed : int
    per_task : int
        Clips per true gesture (fewer if a gesture has fewer clips in ``splits``).
    splits : sequence of str

    Returns
    -------
    pandas.DataFrame
        The chosen rows (columns :data:`PREDICTION_COLUMNS`), gestures in task order, index reset.

    Raises
    ------
    repro.errors.DataError
        Bad columns or values (as :func:`execute_predictions`), or no row in ``splits``.
    """
    frame = _check_predictions(predictions)
    seed = check_seed(seed)
    if isinstance(per_task, bool) or not isinstance(per_task, (int, np.integer)) or per_task < 1:
        raise ConfigError(f"robot.per_task must be an integer >= 1, got {per_task!r}")
    splits = [str(s) for s in splits]
    frame = frame[frame["split"].isin(splits)]
    if frame.empty:
        raise DataError(f"no videos in split(s) {splits}", source="predictions", field="split")
    import pandas as pd

    order = frame.assign(_key=[episode_seed(seed, v) for v in frame["video_id"]])
    chosen = [
        order[order["gesture"] == task].sort_values(["_key", "video_id"], kind="stable").head(int(per_task))
        for task in TASK_ENVS
    ]
    return pd.concat(chosen).drop(columns="_key").reset_index(drop=True)


def simulator_versions() -> dict[str, str]:
    """Installed robosuite, mujoco, numpy and scipy versions (part of every robot cache key)."""
    from importlib import metadata

    out = {}
    for lib in ("robosuite", "mujoco", "numpy", "scipy"):
        try:
            out[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            out[lib] = "none"
    return out


def outcome_config(cfg: RobotConfig) -> dict:
    """The part of the robot config that can change an episode's outcome (JSON-ready)."""
    plain = as_plain(cfg)
    # enabled/tasks/episodes/target/frames/filmstrips choose *whether* or *which* benchmark episodes run or
    # how they are shown, not how an episode ends; per_task is keyed as the effective value.
    for key in ("enabled", "tasks", "episodes", "target_success_rate", "frames", "frame_camera",
                "frame_width", "frame_height", "per_task", "filmstrips"):
        plain.pop(key, None)
    return plain


def recognised_cache_config(predictions, robot_cfg: RobotConfig, *, seed: int, per_task: int | None = None,
                            splits=RECOGNISED_SPLITS) -> dict[str, Any]:
    """Everything the result of :func:`execute_recognised` depends on, as JSON-ready content.

    Pure (runs no simulation): the selected clips (video id, split, true and predicted
    gesture), the base seed, the outcome-relevant robot config (gains, budgets, perception
    error, ...) and the versions of robosuite, mujoco, numpy and scipy. Hash it with the robot
    code's version for the cache key, e.g. ``StageCache.key("robot", recognised_cache_config(...))``
    (``code_version`` covers the source files; the versions here cover the simulator).

    Parameters
    ----------
    predictions, robot_cfg, seed, per_task, splits
        As for :func:`execute_recognised`.

    Returns
    -------
    dict
        ``{"clips": [[video_id, split, gesture, predicted], ...], "per_task", "seed", "splits",
        "robot", "versions"}``; ``predicted`` is None for "no decision".
    """
    check_config(robot_cfg)
    per_task = robot_cfg.per_task if per_task is None else per_task
    chosen = select_clips(predictions, seed=seed, per_task=per_task, splits=splits)
    clips = [
        [r.video_id, r.split, r.gesture, None if _is_missing(r.predicted) else str(r.predicted)]
        for r in chosen.itertuples(index=False)
    ]
    return {
        "clips": clips,
        "per_task": int(per_task),
        "seed": int(seed),
        "splits": [str(s) for s in splits],
        "robot": outcome_config(robot_cfg),
        "versions": simulator_versions(),
    }


def execute_recognised(predictions, robot_cfg: RobotConfig, *, seed: int, per_task: int | None = None,
                       splits=RECOGNISED_SPLITS) -> dict[str, Any]:
    """Run the recognised task of a few test clips per gesture and summarise per task.

    The default reproduction's robot stage: :func:`select_clips` picks up to ``per_task``
    clips per true gesture, each runs an episode of its **recognised** gesture's task (as in
    :func:`execute_predictions`: episode seed from ``seed`` and the video id, the object pose
    from the noisy estimate of ``robot_cfg.perception``) and is scored on its **intended** task.
    Deterministic for the same inputs except the ``seconds`` fields (wall clock).

    Parameters
    ----------
    predictions : pandas.DataFrame
        One row per video, columns :data:`PREDICTION_COLUMNS` (all splits may be passed).
    robot_cfg : repro.config.RobotConfig
    seed : int
        Base seed (the run's seed).
    per_task : int, optional
        Clips per true gesture (default ``robot_cfg.per_task``).
    splits : sequence of str
        Splits to draw clips from (default :data:`RECOGNISED_SPLITS`).

    Returns
    -------
    dict
        JSON-ready:

        - ``tasks``: per true gesture ``{"clips", "successes", "success_rate", "ci_low",
          "ci_high", "executed_successes", "steps_per_episode", "seconds_per_episode"}``
          (Wilson 95 % interval; rates None for a gesture without clips; steps and seconds
          over the episodes that ran);
        - ``confusion``: ``{"labels": tasks, "columns": tasks + ["none"], "counts"}``, rows =
          intended (true) gesture, columns = task executed (the recognised one; "none" = no
          decision, nothing ran);
        - ``metrics``: scalars as :func:`execute_predictions` (``task_success_rate`` with
          ``_ci_low``/``_ci_high``, per split, ``executed_task_success_rate``,
          ``robot_steps_per_episode``, ``robot_seconds_per_episode``) plus
          ``task_<gesture>_success_rate``;
        - ``videos``: the per-episode records of :func:`execute_predictions`;
        - ``budget``: ``{"per_task", "splits", "seed", "episodes", "seconds_total"}``
          (``seconds_total``: wall clock of the whole call, environments' construction included).

    Raises
    ------
    repro.errors.DataError
        Bad predictions, or no clip in ``splits``.
    repro.errors.ConfigError
        Bad robot config or ``per_task``.
    """
    import time

    start = time.perf_counter()
    check_config(robot_cfg)
    seed = check_seed(seed)
    per_task = robot_cfg.per_task if per_task is None else per_task
    chosen = select_clips(predictions, seed=seed, per_task=per_task, splits=splits)
    videos = _execute(chosen, robot_cfg, seed=seed)
    metrics = _prediction_metrics(videos)
    tasks: dict[str, dict] = {}
    columns = [*TASK_ENVS, NOT_EXECUTED]
    counts = [[0] * len(columns) for _ in TASK_ENVS]
    for i, task in enumerate(TASK_ENVS):
        rows = [v for v in videos if v["gesture"] == task]
        ran = [v for v in rows if v["task_executed"] is not None]
        k, n = sum(v["success"] for v in rows), len(rows)
        low, high = proportion_interval(k, n)
        tasks[task] = {
            "clips": n,
            "successes": k,
            "success_rate": k / n if n else None,
            "ci_low": low,
            "ci_high": high,
            "executed_successes": sum(v["executed_success"] for v in ran),
            "steps_per_episode": float(np.mean([v["steps"] for v in ran])) if ran else None,
            "seconds_per_episode": float(np.mean([v["seconds"] for v in ran])) if ran else None,
        }
        if n:
            metrics[f"task_{task}_success_rate"] = k / n
        for v in rows:
            counts[i][columns.index(v["task_executed"] or NOT_EXECUTED)] += 1
    seconds = time.perf_counter() - start
    log.info(
        "robot: %d recognised test clips (%d per task), intended task succeeded for %d, %.1f s",
        len(videos), per_task, sum(v["success"] for v in videos), seconds,
    )
    return {
        "tasks": tasks,
        "confusion": {"labels": list(TASK_ENVS), "columns": columns, "counts": counts},
        "metrics": metrics,
        "videos": videos,
        "budget": {"per_task": int(per_task), "splits": [str(s) for s in splits], "seed": seed,
                   "episodes": sum(v["task_executed"] is not None for v in videos), "seconds_total": seconds},
    }
