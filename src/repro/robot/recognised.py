"""The default reproduction's robot budget: a few recognised test clips per task, executed.

:func:`execute_recognised` runs :func:`repro.robot.validation.execute_predictions`' chain
(recognised gesture -> its task -> success of the intended task) for a small, seeded selection
of test clips per gesture (:func:`select_clips`) and adds the per-task summary and the
intended-vs-executed confusion; :func:`recognised_cache_config` is the content its result
depends on (the cache key of the ``robot`` stage, :mod:`repro.app.robot_stage`).
"""
from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pandas as pd

from repro.config import RobotConfig, as_plain
from repro.errors import ConfigError, DataError
from repro.robot.tasks import TASK_ENVS, check_config, check_seed
from repro.robot.validation import _check_predictions, _execute, _is_missing, _prediction_metrics, episode_seed
from repro.evaluation.stats import proportion_interval

__all__ = [
    "execute_recognised", "select_clips", "recognised_cache_config", "outcome_config", "simulator_versions",
    "RECOGNISED_SPLITS", "NOT_EXECUTED",
]

log = logging.getLogger("repro.robot")

RECOGNISED_SPLITS = ("test",)
"""Splits :func:`execute_recognised` draws its clips from by default (the paper's test videos)."""

NOT_EXECUTED = "none"
"""Confusion column of clips for which the recogniser made no decision (nothing ran)."""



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
