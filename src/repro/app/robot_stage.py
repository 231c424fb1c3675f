"""The end-to-end robot stage of ``repro run`` (``robot.enabled=true``; on in ``experiment=paper_tables``).

Recognised gesture -> its task on the simulated Kinova Gen3 -> success of the intended task,
for ``robot.per_task`` test clips per gesture (:func:`repro.robot.recognised.execute_recognised`),
plus the command latency (:func:`repro.robot.latency.command_latency`) and one filmstrip per task
(:func:`repro.robot.frames.filmstrips`). Both parts go through :func:`repro.run.stages.cached_stage`
under content keys, so a rerun of the same reproduction simulates and renders nothing (it still
imports :mod:`repro.robot`, i.e. robosuite, for the pure key functions: about 0.5 s).

The stage runs once per run, on the run's own ``seed``, from the fitted experiment only (its
predictions, classifier, normaliser and test clips): nothing else of a run, or of a loop over
seeds around it, enters it.

The latency is a wall-clock measurement; it is stored with the episodes it was measured beside
and reused on a cache hit (``latency["measured_in_this_run"]`` says which), because measuring it
needs the simulator that a rerun must not start.
"""
from __future__ import annotations

import base64
import logging
from typing import Any

import pandas as pd

from repro.store.cache import CacheEntry, StageCache
from repro.config import RunConfig
from repro.run.experiment import TIMING_METRICS, Experiment
from repro.run.stages import cached_stage, timed

__all__ = ["ROBOT_SPLITS", "FILMSTRIP_OPTIONS", "robot_stage", "without_wall_clock"]

log = logging.getLogger("repro.run.pipeline")

ROBOT_SPLITS = ("test",)
"""Splits the stage draws its clips from (the paper's test videos; training videos are not commands)."""

FILMSTRIP_OPTIONS = {"n_frames": 5, "width": 160, "height": 120, "fmt": "jpeg", "quality": 80}
"""Filmstrip size in the report: 5 frames of 160 x 120, JPEG (about 13 kB a task, docs/robot.md)."""


def _predictions(exp: Experiment) -> pd.DataFrame:
    meta = exp.meta
    return pd.DataFrame({
        "video_id": meta["video_id"].astype(str).to_numpy(), "split": meta["split"].astype(str).to_numpy(),
        "gesture": meta["gesture"].astype(str).to_numpy(), "predicted": [str(p) for p in exp.predicted],
    })


def _execution(exp: Experiment, cfg: RunConfig, preds: pd.DataFrame) -> dict[str, Any]:
    """Episodes of the selected clips, then the latency on the test clips (one robosuite session)."""
    from repro.robot.latency import command_latency  # imports robosuite
    from repro.robot.recognised import execute_recognised

    out = execute_recognised(preds, cfg.robot, seed=cfg.seed, splits=ROBOT_SPLITS)
    clips = exp.loaded.data.landmarks[exp.mask("test")]
    latency = command_latency(clips, classifier=exp.classifier, normaliser=exp.normaliser,
                              extractor=exp.extractor, robot_cfg=cfg.robot, seed=cfg.seed)
    out["latency"] = latency
    return out


def _filmstrips(cfg: RunConfig) -> dict[str, Any]:
    from repro.robot.frames import filmstrips  # imports robosuite

    strips = filmstrips(cfg.robot, seed=cfg.seed, **FILMSTRIP_OPTIONS)
    for strip in strips["strips"].values():  # JSON-ready: the image as base64 text
        strip["image_base64"] = base64.b64encode(strip.pop("image")).decode("ascii")
    return strips


def robot_stage(exp: Experiment, cfg: RunConfig, *, cache: StageCache | None = None) -> dict[str, Any]:
    """Execute the recognised gesture of ``robot.per_task`` test clips per gesture; filmstrips, latency.

    Parameters
    ----------
    exp : Experiment
        The fitted experiment (its per-video predictions choose the tasks).
    cfg : RunConfig
        ``cfg.robot`` (budgets, perception error, per_task, filmstrips) and ``cfg.seed``.
    cache : StageCache, optional
        Stages ``robot`` and ``robot_filmstrips``; ``None`` simulates every time.

    Returns
    -------
    dict
        JSON-ready, stored as results.json ``robot``: ``tasks``, ``confusion``, ``metrics``,
        ``videos``, ``budget`` (:func:`~repro.robot.recognised.execute_recognised`), ``latency``
        (:func:`~repro.robot.latency.command_latency` + ``measured_in_this_run``) and
        ``filmstrips`` (``available``, ``reason``, ``renderer``, ``strips``: per task the
        fields of :func:`~repro.robot.frames.filmstrips` with ``image_base64`` for the image;
        ``{"available": False, "reason": "robot.filmstrips=false"}`` when switched off).
    """
    from repro.robot.frames import filmstrip_cache_config  # pure, but imports the robot package
    from repro.robot.recognised import recognised_cache_config

    preds = _predictions(exp)
    record = exp.cache
    with timed(exp.timings, "robot"):
        content = recognised_cache_config(preds, cfg.robot, seed=cfg.seed, splits=ROBOT_SPLITS)
        fresh = []
        out = cached_stage(
            cache, "robot", config=content, inputs={"model": (record.get("model") or {}).get("key")},
            compute=lambda: fresh.append(True) or _execution(exp, cfg, preds),
            save=lambda value: CacheEntry(data={"robot": value}), load=lambda entry: entry.data["robot"],
            record=record, describe={"clips": len(content["clips"]), "seed": cfg.seed},
        )
        out = dict(out, latency=dict(out["latency"], measured_in_this_run=bool(fresh)))
    if cfg.robot.filmstrips:
        with timed(exp.timings, "robot_filmstrips"):
            out["filmstrips"] = cached_stage(
                cache, "robot_filmstrips",
                config=filmstrip_cache_config(cfg.robot, seed=cfg.seed, **FILMSTRIP_OPTIONS), inputs={},
                compute=lambda: _filmstrips(cfg), save=lambda value: CacheEntry(data={"filmstrips": value}),
                load=lambda entry: entry.data["filmstrips"], record=record, describe={"seed": cfg.seed},
            )
        if not out["filmstrips"]["available"]:
            log.warning("[robot] %s", out["filmstrips"]["reason"])
    else:
        out["filmstrips"] = {"available": False, "reason": "robot.filmstrips=false", "renderer": None, "strips": {}}
    return out


def without_wall_clock(robot: dict[str, Any]) -> dict[str, Any]:
    """results.json ``robot`` without its wall-clock fields (what two runs of one config share).

    Drops the latency, ``budget.seconds_total``, per-task ``seconds_per_episode``, per-video
    ``seconds`` and the metrics of :data:`repro.run.experiment.TIMING_METRICS`; everything else is
    identical for the same config and seed.
    """
    out = {k: v for k, v in robot.items() if k != "latency"}
    out["budget"] = {k: v for k, v in robot["budget"].items() if k != "seconds_total"}
    out["tasks"] = {t: {k: v for k, v in row.items() if k != "seconds_per_episode"} for t, row in robot["tasks"].items()}
    out["videos"] = [{k: v for k, v in row.items() if k != "seconds"} for row in robot["videos"]]
    out["metrics"] = {k: v for k, v in robot["metrics"].items() if k not in TIMING_METRICS}
    return out
