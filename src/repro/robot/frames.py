"""Offscreen frames of robot episodes (start and end of an episode) as PNG files, for reports.

Rendering needs an OpenGL context without a display. robosuite 1.5.1 selects EGL on Linux
unless ``MUJOCO_GL`` is ``osmesa`` or ``glx``; with Debian's Mesa EGL (``libegl-mesa0``, software
rendering) that works on a machine without GPU. OSMesa needs ``libOSMesa``, which is not
installed here (docs/robot.md has the measured status).

Frames come from a separate environment built with an offscreen renderer, so the benchmark's
episodes and timings are not affected by rendering; the episode itself is the same seeded
episode (same outcome) as in :func:`repro.robot.validation.run_benchmark`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from repro.config import RobotConfig
from repro.robot.tasks import make_env, run_episode

__all__ = ["render", "record_frames"]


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
