"""Command latency: from the end of a gesture clip to the first command the arm receives.

The chain a deployed system runs when a clip ends: clip features (``extractor``), their
normalisation (``normaliser``), the GMM's per-landmark responsibilities and the vote
(``classifier.predict``), then the task dispatch: the gesture's skill is looked up, the object
pose estimate is taken (:func:`repro.robot.tasks.pose_estimate`) and the skill computes its
first action, which is handed to the arm's controller (``env.step``). The robot is assumed to
be waiting: its environment is built and reset before the clip ends (a real arm is powered on
before it is given commands), so neither environment construction nor reset is counted.

Landmark detection (MediaPipe, per frame, while the clip is being recorded) is not part of
this latency: it runs during the clip. The paper's 0.33 s/frame is that per-frame detection
time, measured elsewhere (:mod:`repro.video.probe`).
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from repro.config import RobotConfig
from repro.errors import DataError
from repro.robot.skills import run_skill
from repro.robot.tasks import TASK_ENVS, TaskEnvs, check_config, check_seed, pose_estimate

__all__ = ["command_latency"]


class _FirstCommand(Exception):
    """Raised by the probe at the first command: the skill need not run further."""


def _waiting_state(env, *, seed: int) -> np.ndarray:
    """Reset ``env`` with ``seed`` (untimed: the robot waits before the clip ends); its state."""
    saved = np.random.get_state()
    try:
        np.random.seed(seed)
        env.reset()
    finally:
        np.random.set_state(saved)
    return env.sim.get_state().flatten()


def _dispatch_seconds(env, task: str, waiting: np.ndarray, *, seed: int, cfg: RobotConfig) -> float:
    """Seconds from the recognised gesture to the first command handed to the controller.

    The waiting state is restored first (a few microseconds, untimed) instead of a reset (a
    model rebuild, 0.1-0.4 s): the skill up to its first command reads the simulation only.
    """
    env.sim.set_state_from_flattened(waiting)
    env.sim.forward()
    sent: list[float] = []

    def probe(step: int) -> None:
        sent.append(time.perf_counter())
        raise _FirstCommand

    start = time.perf_counter()
    estimate, _ = pose_estimate(task, env, seed=seed, cfg=cfg)
    try:
        run_skill(task, env, max_steps=getattr(cfg.max_steps, task), params=cfg.skill,
                  perception=estimate, on_command=probe)
    except _FirstCommand:
        pass
    if not sent:
        raise DataError(f"the {task} skill sent no command (step budget 0?)")
    return sent[0] - start


def _first_step_seconds(env, waiting: np.ndarray) -> float:
    """Wall time of one control step (controller + 1/control_freq s of physics) from ``waiting``."""
    env.sim.set_state_from_flattened(waiting)
    env.sim.forward()
    start = time.perf_counter()
    env.step(np.zeros(env.action_dim))
    return time.perf_counter() - start


def command_latency(clips, *, classifier, normaliser, extractor, robot_cfg: RobotConfig, seed: int = 0,
                    repeats: int = 5) -> dict[str, Any]:
    """Time from the end of each clip to the first command of its recognised task, per stage.

    For each clip (one at a time, as clips arrive): recognition = ``classifier.predict(
    normaliser.transform(extractor.transform(clip[None])))`` timed ``repeats`` times; then the
    dispatch of the recognised task (see the module docstring) ``repeats`` times in a waiting
    environment of that task. Per stage the fastest of the repeats is kept (the least disturbed
    by other load, as :func:`repro.evaluation.metrics.best_time`), then the clips' median and maximum
    are reported.

    Parameters
    ----------
    clips : ndarray of shape (n_clips, n_frames, n_landmarks, 3)
        Landmark clips (e.g. the test videos' ``landmarks``).
    classifier, normaliser, extractor
        The fitted recogniser's parts, as :func:`repro.run.pipeline` holds them
        (``Experiment.classifier``, ``.normaliser``, ``.extractor``).
    robot_cfg : repro.config.RobotConfig
    seed : int
        Seed of each task's waiting scene (one reset per task; clip ``i`` draws its pose-estimate
        error from ``seed + i``).
    repeats : int
        >= 1.

    Returns
    -------
    dict
        JSON-ready: ``clips``, ``repeats``, ``predicted`` (gesture per clip),
        ``recognition_seconds`` / ``dispatch_seconds`` / ``first_step_seconds`` /
        ``total_seconds`` (each ``{"median", "max", "per_clip": [...]}``; total = recognition +
        dispatch, i.e. until the first command is handed to the arm's controller;
        ``first_step_seconds`` is the wall time of that first control step, reported apart).

    Raises
    ------
    repro.errors.DataError
        ``clips`` is not a non-empty 4-D array, or the classifier predicts a gesture with no task.
    """
    from repro.evaluation.metrics import best_time

    check_config(robot_cfg)
    seed = check_seed(seed)
    clips = np.asarray(clips, dtype=float)
    if clips.ndim != 4 or clips.shape[0] == 0 or clips.shape[-1] != 3:
        raise DataError(f"clips must have shape (n_clips, n_frames, n_landmarks, 3), got {clips.shape}")
    if isinstance(repeats, bool) or int(repeats) < 1:
        raise DataError(f"repeats must be >= 1, got {repeats!r}")
    repeats = int(repeats)
    check_seed(seed + len(clips) - 1)
    predicted: list[str] = []
    recog: list[float] = []
    dispatch: list[float] = []
    first_step: list[float] = []
    waiting: dict[str, np.ndarray] = {}
    with TaskEnvs(robot_cfg) as envs:
        for i, clip in enumerate(clips):
            one = clip[None]

            def recognise(one=one):
                return classifier.predict(normaliser.transform(extractor.transform(one)))

            gesture = str(recognise()[0])
            if gesture not in TASK_ENVS:
                raise DataError(f"clip {i}: recognised gesture '{gesture}' has no task; tasks: {list(TASK_ENVS)}")
            recog.append(best_time(recognise, repeats=repeats))
            env = envs.get(gesture)  # built and warmed up outside the timing
            if gesture not in waiting:  # one scene per task: a reset rebuilds the model (slow)
                waiting[gesture] = _waiting_state(env, seed=seed)
            dispatch.append(min(_dispatch_seconds(env, gesture, waiting[gesture], seed=seed + i, cfg=robot_cfg)
                                for _ in range(repeats)))
            first_step.append(min(_first_step_seconds(env, waiting[gesture]) for _ in range(repeats)))
            predicted.append(gesture)
    total = [r + d for r, d in zip(recog, dispatch)]

    def summary(values: list[float]) -> dict[str, Any]:
        return {"median": float(np.median(values)), "max": float(np.max(values)), "per_clip": [float(v) for v in values]}

    return {
        "clips": len(clips),
        "repeats": repeats,
        "predicted": predicted,
        "recognition_seconds": summary(recog),
        "dispatch_seconds": summary(dispatch),
        "first_step_seconds": summary(first_step),
        "total_seconds": summary(total),
    }
