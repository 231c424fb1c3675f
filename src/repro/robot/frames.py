"""Offscreen frames of robot episodes, for reports: start/end PNG files and per-task filmstrips.

:func:`filmstrips` returns, per task, one small image (4-6 frames side by side, from the start
of a seeded episode to its end) as encoded bytes plus metadata, or the reason why no image
could be rendered; it writes nothing. :func:`record_frames` writes start and end PNGs.

Rendering needs an OpenGL context without a display. robosuite 1.5.1 selects EGL on Linux
unless ``MUJOCO_GL`` is ``osmesa`` or ``glx``; with Debian's Mesa EGL (``libegl-mesa0``, software
rendering) that works on a machine without GPU. OSMesa needs ``libOSMesa``, which is not
installed here (docs/robot.md has the measured status).

Frames come from a separate environment built with an offscreen renderer, so the benchmark's
episodes and timings are not affected by rendering; the episode itself is the same seeded
episode (same outcome) as in :func:`repro.robot.validation.run_benchmark`.
"""
from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from repro.config import RobotConfig
from repro.errors import ConfigError
from repro.robot.tasks import TASK_ENVS, check_seed, make_env, run_episode
from repro.robot.recognised import outcome_config, simulator_versions

__all__ = ["render", "record_frames", "filmstrips", "filmstrip_cache_config", "strip_frame_steps", "FILMSTRIP_CAMERA", "FILMSTRIP_FORMATS"]

FILMSTRIP_CAMERA = "sideview"
"""robosuite camera of the filmstrips: at 160 x 120 it shows the whole arm and the cubes (the
``frontview`` of ``robot.frame_camera`` is too far away at that size; the cubes are a few pixels)."""

FILMSTRIP_FORMATS = {"jpeg": "image/jpeg", "png": "image/png"}
"""Image formats :func:`filmstrips` writes, with their MIME types (for a data: URI)."""


def render(env, *, camera: str, width: int, height: int) -> np.ndarray:
    """Render ``camera`` of ``env`` now.

    Returns
    -------
    numpy.ndarray
        Shape (height, width, 3), uint8, first row at the top of the image.
    """
    image = env.sim.render(width=width, height=height, camera_name=camera)
    # MuJoCo renders in OpenGL's convention (first row at the bottom).
    return np.ascontiguousarray(np.asarray(image)[::-1])


def _write_png(image: np.ndarray, path: Path) -> None:
    from PIL import Image

    tmp = path.with_name(f".{path.name}.tmp")
    Image.fromarray(image).save(tmp, format="PNG")
    tmp.replace(path)


def record_frames(cfg: RobotConfig, *, seed: int, out_dir: Path) -> list[dict]:
    """Write start and end frames of one seeded episode of each task in ``cfg.tasks``.

    Parameters
    ----------
    cfg : repro.config.RobotConfig
        ``frame_camera``, ``frame_width`` and ``frame_height`` set the images.
    seed : int
        Episode seed (the first seed of ``repro robot``).
    out_dir : Path
        Directory for ``<task>_seed<seed>_start.png`` and ``..._end.png`` (created).

    Returns
    -------
    list of dict
        Per task: ``task, seed, success, start, end`` (file names relative to ``out_dir``).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    records = []
    for task in cfg.tasks:
        env = make_env(task, cfg, offscreen=True)
        images: dict[str, np.ndarray] = {}

        def observe(moment: str, env=env) -> None:
            images[moment] = render(env, camera=cfg.frame_camera, width=cfg.frame_width, height=cfg.frame_height)

        try:
            result = run_episode(env, task, seed=seed, cfg=cfg, observe=observe)
        finally:
            env.close()
        names = {}
        for moment, image in images.items():
            names[moment] = f"{task}_seed{seed}_{moment}.png"
            _write_png(image, out_dir / names[moment])
        records.append({"task": task, "seed": seed, "success": result.success, **names})
    return records


def strip_frame_steps(steps: int, n_frames: int) -> list[int]:
    """Control steps at which a filmstrip's frames are taken: evenly from 0 to ``steps``.

    Frame ``i`` shows the state after ``round(i * steps / (n_frames - 1))`` control steps, so
    the first frame is the start (after the reset) and the last the end of the episode. With
    fewer steps than frames, steps repeat.
    """
    if n_frames < 2:
        raise ConfigError(f"a filmstrip needs >= 2 frames, got {n_frames}")
    return [int(round(i * steps / (n_frames - 1))) for i in range(n_frames)]


def _encode(image: np.ndarray, fmt: str, quality: int) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    if fmt == "jpeg":
        # No EXIF/timestamps are written, so the same pixels give the same bytes.
        Image.fromarray(image).save(buf, format="JPEG", quality=quality, optimize=True)
    else:
        Image.fromarray(image).save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def _strip(env, task: str, *, seed: int, cfg: RobotConfig, n_frames: int, width: int, height: int,
           camera: str, fmt: str, quality: int) -> dict[str, Any]:
    """Run one episode, keeping the simulation state at every step; render the chosen ones."""
    cameras = list(env.sim.model.camera_names)
    if camera not in cameras:
        raise ConfigError(f"filmstrip camera '{camera}' is not in the {task} scene; cameras: {cameras}")
    states: list[np.ndarray] = []
    # The state before each command, plus the final one: states[i] is after i control steps.
    result = run_episode(env, task, seed=seed, cfg=cfg,
                         on_command=lambda step: states.append(env.sim.get_state().flatten()))
    states.append(env.sim.get_state().flatten())
    chosen = strip_frame_steps(result.steps, n_frames)
    frames = []
    for step in chosen:
        env.sim.set_state_from_flattened(states[step])
        env.sim.forward()
        frames.append(render(env, camera=camera, width=width, height=height))
    strip = np.concatenate(frames, axis=1)
    data = _encode(strip, fmt, quality)
    return {
        "task": task, "seed": seed, "camera": camera, "success": result.success, "steps": result.steps,
        "frame_steps": chosen, "frame_seconds": [s / cfg.control_freq for s in chosen],
        "frames": n_frames, "frame_width": width, "frame_height": height,
        "width": int(strip.shape[1]), "height": int(strip.shape[0]),
        "format": fmt, "mime": FILMSTRIP_FORMATS[fmt], "bytes": len(data), "image": data,
    }


def filmstrips(cfg: RobotConfig, *, seed: int, tasks: Sequence[str] | None = None, n_frames: int = 5,
               width: int = 160, height: int = 120, fmt: str = "jpeg", quality: int = 80,
               camera: str = FILMSTRIP_CAMERA) -> dict[str, Any]:
    """Per task one filmstrip: ``n_frames`` frames of a seeded episode side by side, encoded.

    The episode is the same seeded episode :func:`repro.robot.tasks.run_episode` runs (same
    scene, same pose-estimate error from ``cfg.perception``, same outcome), in an environment
    of its own with an offscreen renderer (EGL here; see docs/robot.md). Every control step's
    simulation state is kept (a few hundred floats), and only the chosen states are restored
    and rendered (:func:`strip_frame_steps`: start, end and evenly between), so the episode
    runs once and renders ``n_frames`` times. Writes nothing.

    Parameters
    ----------
    cfg : repro.config.RobotConfig
    seed : int
        Episode seed (the same for every task).
    tasks : sequence of str, optional
        Default ``cfg.tasks``.
    n_frames : int
        Frames per strip, 2-12 (4-6 is the useful range: start, approach, contact, end).
    width, height : int
        Size of one frame in pixels (16-640 x 16-480); the strip is ``n_frames * width`` wide.
    fmt : {"jpeg", "png"}
        JPEG (``quality`` 1-95) is several times smaller for rendered scenes.
    camera : str
        A robosuite camera of the task's scene (default :data:`FILMSTRIP_CAMERA`).

    Returns
    -------
    dict
        ``{"available": True, "reason": None, "renderer": MUJOCO_GL or "egl (robosuite's
        default)", "strips": {task: {...}}}`` with per task ``task, seed, success, steps,
        camera, frame_steps, frame_seconds, frames, frame_width, frame_height, width, height, format,
        mime, bytes`` (size of the encoded image) and ``image`` (the encoded bytes); or, when
        no offscreen renderer can be created or used, ``{"available": False, "reason": "one
        line", "renderer": ..., "strips": {}}`` -- never an exception for a missing renderer.

    Raises
    ------
    repro.errors.ConfigError
        Bad arguments (unknown task or format, sizes out of range) -- these are the caller's
        mistakes, not the machine's.
    """
    tasks = list(cfg.tasks if tasks is None else tasks)
    unknown = [t for t in tasks if t not in TASK_ENVS]
    if unknown or not tasks:
        raise ConfigError(f"filmstrip tasks must be among {list(TASK_ENVS)}, got {tasks}")
    if fmt not in FILMSTRIP_FORMATS:
        raise ConfigError(f"filmstrip format must be one of {list(FILMSTRIP_FORMATS)}, got {fmt!r}")
    if not 2 <= n_frames <= 12:
        raise ConfigError(f"filmstrip n_frames must be in [2, 12], got {n_frames}")
    if not (16 <= width <= 640 and 16 <= height <= 480):
        raise ConfigError(f"filmstrip frame size must be within 16-640 x 16-480 px, got {width}x{height}")
    if not 1 <= quality <= 95:
        raise ConfigError(f"filmstrip JPEG quality must be in [1, 95], got {quality}")
    seed = check_seed(seed)
    renderer = os.environ.get("MUJOCO_GL") or "egl (robosuite's default)"
    strips: dict[str, dict] = {}
    for task in tasks:
        try:
            env = make_env(task, cfg, offscreen=True)
        except ConfigError:
            raise
        except Exception as exc:  # no OpenGL context: report why, show numbers only
            return _unavailable(renderer, exc)
        try:
            strips[task] = _strip(env, task, seed=seed, cfg=cfg, n_frames=n_frames, width=width,
                                  height=height, camera=camera, fmt=fmt, quality=quality)
        except ConfigError:
            raise
        except Exception as exc:
            return _unavailable(renderer, exc)
        finally:
            env.close()
    return {"available": True, "reason": None, "renderer": renderer, "strips": strips}


def filmstrip_cache_config(cfg: RobotConfig, *, seed: int, tasks: Sequence[str] | None = None,
                           **options: Any) -> dict[str, Any]:
    """Everything the output of :func:`filmstrips` depends on, as JSON-ready content (pure).

    The episode's outcome-relevant robot config, the seed, the tasks, the image options
    (``options``: :func:`filmstrips`' keyword arguments), the simulator versions and the
    renderer (``MUJOCO_GL``: another renderer may succeed where this one could not, or draw
    other pixels). Hash it with the code version for the cache key.
    """
    return {
        "robot": outcome_config(cfg), "seed": int(seed), "tasks": list(cfg.tasks if tasks is None else tasks),
        "options": dict(sorted(options.items())), "versions": simulator_versions(),
        "renderer": os.environ.get("MUJOCO_GL") or "",
    }


def _unavailable(renderer: str, exc: BaseException) -> dict[str, Any]:
    first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    reason = (f"no offscreen renderer (MUJOCO_GL={renderer}): {type(exc).__name__}: {first}"
              " -- install Mesa's EGL (libegl-mesa0) or OSMesa (libosmesa6) to get filmstrips")
    return {"available": False, "reason": reason, "renderer": renderer, "strips": {}}
