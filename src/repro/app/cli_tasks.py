"""The task function of each Hydra command of ``repro``: composed config -> dataclasses -> library.

:data:`COMMANDS` maps a command name to its primary config and task; :mod:`repro.app.cli`
wraps each task (validation, one-line errors) and hands it to Hydra. Imports of the stages a
task runs stay inside the task, so ``repro --help`` and the other commands do not load them.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

from repro import paths
from repro.errors import ConfigError

__all__ = ["COMMANDS", "conf_dir", "output_dir", "generate_task", "run_task", "calibrate_task", "render_task",
           "extract_task", "robot_task"]

log = logging.getLogger("repro")


def conf_dir() -> Path:
    """The ``conf/`` directory of the project (``REPRO_CONF_DIR`` overrides)."""
    path = paths.conf_dir()
    if not (path / "run.yaml").is_file():
        raise ConfigError(
            f"config directory {path} not found (expected run.yaml in it); install repro "
            "editable from its checkout (`make venv`) or set REPRO_CONF_DIR"
        )
    return path


def output_dir() -> Path:
    """The running Hydra job's output directory (a task's run directory)."""
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def _to_object(cfg, schema):
    from omegaconf import OmegaConf

    obj = OmegaConf.to_object(cfg)
    assert isinstance(obj, schema), type(obj)
    return obj


def generate_task(cfg) -> None:
    from repro.config import GenerateConfig
    from repro.data.load import write_generated

    settings = _to_object(cfg, GenerateConfig)
    out = output_dir()
    manifest = write_generated(settings, out)
    log.info("wrote %s (%d videos) and manifest.json to %s", manifest["table"], manifest["n_videos"], out)


def run_task(cfg):
    # Tracking, resume and job status live in repro.app.jobs; the pipeline itself is
    # repro.run.pipeline.run_pipeline (see repro.app.jobs.run_job).
    from repro.app.jobs import execute_run

    outcome = execute_run(cfg)
    _warn_cache_size(cfg)
    return outcome


def _warn_cache_size(cfg) -> None:
    """One line when the stage cache is larger than :data:`repro.store.cache.WARN_BYTES` (a single run,
    or the first job of a sweep: not once per job)."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    from repro.store.cache import StageCache

    try:  # a finished run never fails because its cache could not be measured
        if HydraConfig.initialized() and (OmegaConf.select(HydraConfig.get(), "job.num",
                                                           throw_on_missing=False) or 0) > 0:
            return
        line = StageCache.from_config(cfg.cache).size_warning()
    except Exception as exc:
        logging.getLogger("repro").debug("cache size not measured: %s", exc)
        return
    if line:
        logging.getLogger("repro").warning("%s", line)


def calibrate_task(cfg):
    from repro.app.calibrate import calibrate
    from repro.config import CalibrateConfig

    _to_object(cfg, CalibrateConfig)  # validate the whole config before the search starts
    calibrate(cfg, output_dir(), conf=conf_dir())  # candidates are derived from the DictConfig


def render_task(cfg) -> None:
    from repro.config import RenderCommandConfig, as_plain
    from repro.store.atomic import write_json_atomic
    from repro.data.load import load_landmarks
    from repro.config import DataSource
    from repro.video.render import render_dataset

    settings = _to_object(cfg, RenderCommandConfig)
    if settings.data.source != DataSource.synthetic:
        raise ConfigError("repro render needs data=synthetic (it draws generated landmarks)")
    settings.video.validate()
    out = output_dir()
    data = load_landmarks(settings.data, seed=settings.seed).data
    manifest = render_dataset(
        data, out, cfg=settings.video.render, seed=settings.seed,
        depth_noise_coeff=settings.data.synth.sensor.depth_noise_coeff, progress=settings.video.progress,
    )
    manifest = {
        "format": "repro-rgbd-clip/1", "seed": settings.seed, "gestures": list(settings.data.gestures),
        "generator": as_plain(settings.data.synth), "render": as_plain(settings.video.render), **manifest,
    }
    write_json_atomic(manifest, out / "manifest.json")  # last: the directory is complete
    log.info(
        "rendered %d clips x %d frames to %s (%.1f ms/frame, %.1f MB colour, %.1f MB depth)",
        manifest["n_clips"], manifest["n_frames"], out, manifest["render_ms_per_frame"],
        manifest["color_bytes"] / 1e6, manifest["depth_bytes"] / 1e6,
    )


def extract_task(cfg):
    from repro.config import ExtractConfig, as_plain
    from repro.video.extract import extract_landmarks, write_extraction

    settings = _to_object(cfg, ExtractConfig)
    if not settings.data.path:
        raise ConfigError("repro extract needs data.path=DIR (a clip directory, a .clip.json or a video file)")
    fmt = settings.output.table_format  # one of TABLE_FORMATS (repro.config.validation checked it)
    ex = extract_landmarks(
        settings.data.path, settings.video, gestures=settings.data.gestures,
        test_person_fraction=settings.data.test_person_fraction, seed=settings.seed,
    )
    out = output_dir()
    write_extraction(ex, out, table_format=fmt, config=as_plain(settings))
    for w in ex.warnings:
        log.warning("%s", w)
    log.info("wrote landmarks.%s and manifest.json to %s; metrics: %s", fmt, out,
             ", ".join(f"{k}={v:.4g}" for k, v in ex.metrics.items()))
    return ex.metrics


def robot_task(cfg):
    from repro.config import RobotCommandConfig
    from repro.store.atomic import write_json_atomic

    settings = _to_object(cfg, RobotCommandConfig)
    # Imports robosuite: a missing or broken install is an OptionalDependencyError (one line).
    from repro.robot.validation import format_table, run_benchmark

    from hydra.core.hydra_config import HydraConfig

    from repro.config import as_plain
    from repro.app.run_record import flatten, run_label, run_tags
    from repro.app.tracking_commands import tracked_command

    out = output_dir()
    overrides = list(HydraConfig.get().overrides.task)
    tags = run_tags(overrides=overrides, run_dir=out, command="robot", seed=settings.seed)
    with tracked_command(settings.tracking, label=f"robot {run_label(overrides, None, 'defaults')}",
                         params=flatten(as_plain(settings)), tags=tags, out_dir=out) as tracker:
        result = run_benchmark(settings.robot, seed=settings.seed)
        out.mkdir(parents=True, exist_ok=True)
        if settings.robot.frames:
            from repro.robot.frames import record_frames

            result["frames"] = record_frames(settings.robot, seed=settings.seed, out_dir=out / "frames")
            log.info("wrote %d frames to %s", 2 * len(result["frames"]), out / "frames")
        if tracker is not None:
            result["mlflow"] = {"run_id": tracker.run_id, "run_name": tracker.name, "tracking_uri": tracker.uri}
            tracker.log_metrics(result["metrics"])  # one batch
        write_json_atomic(result, out / "robot.json")  # last: a robot.json means a complete run
    print(format_table(result))
    log.info("wrote robot.json to %s", out)
    return result["metrics"]


COMMANDS: dict[str, tuple[str, Callable]] = {
    "generate": ("generate", generate_task),
    "run": ("run", run_task),
    "render": ("render", render_task),
    "extract": ("extract", extract_task),
    "robot": ("robot_cmd", robot_task),
    "calibrate": ("calibrate", calibrate_task),
}

