"""The MediaPipe backend: MediaPipe Hands in its own environment, landmarks to camera metres.

``mediapipe==0.10.21`` is the last release that ships its hand model inside the wheel (newer
ones download a ``.task`` file, impossible offline) and it needs numpy<2 and protobuf<5, which
conflict with the main environment. So it lives in ``.venv-mediapipe`` (``make mediapipe-env``)
and runs :mod:`repro.video.mp_worker` as a subprocess per clip; this module only reads the
worker's ``.npz`` and converts:

* with depth: pixel ``(x * width, y * height)`` of each landmark, depth = median of the valid
  depth pixels in a small window there, de-projected with the clip's intrinsics. Samples more
  than ``depth_band_m`` from the hand's median depth (background seen past a fingertip, holes)
  are replaced by MediaPipe's relative depth anchored on the landmarks that have depth;
* colour only (no depth file): z cannot be measured. MediaPipe's metric world landmarks
  (metres, hand-centred, camera-aligned) are placed in the camera frame by the translation that
  best reprojects them onto the image landmarks (linear least squares, 42 equations, 3
  unknowns). The result is flagged: its z is MediaPipe's estimate, its scale rests on
  MediaPipe's hand model and on the assumed intrinsics.
"""
from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from repro.data.schema import BONES, N_LANDMARKS
from repro.errors import DataError, OptionalDependencyError
from repro.paths import in_project
from repro.video.clip import Intrinsics
from repro.config.video import MediaPipeConfig

__all__ = [
    "WORKER", "INSTALL_HINT", "MediaPipeResult", "mediapipe_python", "mediapipe_available", "run_mediapipe",
    "with_depth", "colour_only", "bone_length_stats",
]

WORKER = Path(__file__).with_name("mp_worker.py")
INSTALL_HINT = (
    "run `make mediapipe-env` in the repro checkout (creates .venv-mediapipe with mediapipe==0.10.21, "
    "numpy<2, protobuf<5), or point video.mediapipe.python at such an interpreter"
)


def mediapipe_python(cfg: MediaPipeConfig) -> Path:
    """The MediaPipe environment's interpreter (relative paths: against the project root)."""
    return in_project(cfg.python)


def mediapipe_available(cfg: MediaPipeConfig | None = None) -> bool:
    path = mediapipe_python(cfg or MediaPipeConfig())
    return path.is_file() and os.access(path, os.X_OK)


@dataclass
class MediaPipeResult:
    """The worker's output for one video (see :mod:`repro.video.mp_worker` for the arrays)."""

    image: np.ndarray  # (n, 21, 3) normalised x, y; relative z
    world: np.ndarray  # (n, 21, 3) metres
    score: np.ndarray  # (n,)
    right: np.ndarray  # (n,) int8
    process_s: np.ndarray  # (n,)
    decode_s: np.ndarray  # (n,)
    info: dict
    wall_s: float

    @property
    def found(self) -> np.ndarray:
        return np.isfinite(self.image[:, 0, 0])


def run_mediapipe(
    video: Path, cfg: MediaPipeConfig, *, progress: Callable[[int], None] | None = None,
) -> MediaPipeResult:
    """Run MediaPipe Hands over ``video`` in the optional environment.

    Parameters
    ----------
    video : path of a colour video OpenCV can read.
    cfg : MediaPipeConfig
    progress : callable, optional
        Called with the number of newly processed frames as the worker reports them.

    Raises
    ------
    OptionalDependencyError
        The environment is missing or MediaPipe fails to import or crashes.
    DataError
        The worker cannot decode ``video``.
    """
    python = mediapipe_python(cfg)
    if not (python.is_file() and os.access(python, os.X_OK)):
        raise OptionalDependencyError(f"video.backend=mediapipe: no interpreter at {python}; {INSTALL_HINT}")
    with tempfile.TemporaryDirectory(prefix="repro-mp-") as tmp:
        out = Path(tmp) / "result.npz"
        cmd = [
            str(python), str(WORKER), "--video", str(video), "--out", str(out),
            "--model-complexity", str(cfg.model_complexity),
            "--min-detection-confidence", str(cfg.min_detection_confidence),
            "--min-tracking-confidence", str(cfg.min_tracking_confidence),
            "--max-frames", str(cfg.max_frames), "--progress-every", "25",
        ]
        if cfg.static_image_mode:
            cmd.append("--static-image-mode")
        env = dict(os.environ, GLOG_minloglevel="2", TF_CPP_MIN_LOG_LEVEL="2", PYTHONNOUSERSITE="1")
        env.pop("PYTHONPATH", None)  # the worker must see only its own environment's packages
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
        tail: deque[str] = deque(maxlen=30)
        done = 0
        assert proc.stderr is not None
        for line in proc.stderr:
            if line.startswith("progress "):
                n = int(line.split()[1])
                if progress is not None:
                    progress(n - done)
                done = n
            else:
                tail.append(line.rstrip())
        try:
            rc = proc.wait(timeout=cfg.timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise OptionalDependencyError(f"{video}: MediaPipe worker exceeded {cfg.timeout_s} s") from None
        wall = time.perf_counter() - t0
        messages = "\n".join(t for t in tail if t and not t.startswith(("W0000", "I0000", "INFO:", "WARNING: All")))
        if rc == 3:
            raise DataError(messages.splitlines()[-1] if messages else "MediaPipe worker cannot read it", source=str(video))
        if rc != 0 or not out.is_file():
            raise OptionalDependencyError(
                f"MediaPipe worker failed with exit status {rc} on {video}:\n{messages}\n{INSTALL_HINT}"
            )
        with np.load(out, allow_pickle=False) as r:
            result = MediaPipeResult(
                image=r["image"].astype(np.float64), world=r["world"].astype(np.float64),
                score=r["score"].astype(np.float64), right=r["right"], process_s=r["process_s"],
                decode_s=r["decode_s"], info=json.loads(str(r["info"])), wall_s=wall,
            )
    if progress is not None and len(result.image) > done:
        progress(len(result.image) - done)
    return result


def _window_offsets(k: int) -> tuple[np.ndarray, np.ndarray]:
    d = np.arange(-k, k + 1)
    dy, dx = np.meshgrid(d, d, indexing="ij")
    return dy.ravel(), dx.ravel()


def with_depth(
    image: np.ndarray, world: np.ndarray, depth: np.ndarray, *, intr: Intrinsics, depth_scale_m: float,
    window_px: int, band_m: float,
) -> tuple[np.ndarray, int]:
    """One frame's MediaPipe landmarks + a registered depth image -> camera-frame metres.

    Parameters
    ----------
    image : ndarray of shape (21, 3)
        Normalised image landmarks (x / width, y / height, relative z); NaN if no hand.
    world : ndarray of shape (21, 3)
        MediaPipe world landmarks in metres (their z differences fill in missing depth).
    depth : ndarray of shape (h, w), uint16 (0 = no measurement)

    Returns
    -------
    points : ndarray of shape (21, 3)
        NaN if no hand, or if no landmark has a valid depth sample.
    n_fallback : int
        Landmarks whose z came from MediaPipe's relative depth instead of the depth image.
    """
    out = np.full((N_LANDMARKS, 3), np.nan)
    if not np.isfinite(image[0, 0]):
        return out, 0
    h, w = depth.shape
    uv = image[:, :2] * np.array([w, h])
    dy, dx = _window_offsets(window_px)
    rows = np.clip(np.round(uv[:, 1]).astype(int)[:, None] + dy[None, :], 0, h - 1)
    cols = np.clip(np.round(uv[:, 0]).astype(int)[:, None] + dx[None, :], 0, w - 1)
    samples = depth[rows, cols].astype(np.float64) * depth_scale_m
    samples[samples <= 0] = np.nan
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows are expected
            z = np.nanmedian(samples, axis=1)
            centre = np.nanmedian(z)
    if not np.isfinite(centre):
        return out, N_LANDMARKS
    good = np.isfinite(z) & (np.abs(z - centre) <= band_m)
    if not good.any():
        return out, N_LANDMARKS
    wz = world[:, 2]
    if np.isfinite(wz).all():
        # Anchor MediaPipe's metric relative depth on the landmarks that have a measurement.
        z = np.where(good, z, np.mean(z[good] - wz[good]) + wz)
        fallback = int((~good).sum())
    else:
        z = np.where(good, z, np.nan)
        fallback = 0
    out[:] = intr.deproject(uv, z)
    return out, fallback


def colour_only(image: np.ndarray, world: np.ndarray, *, intr: Intrinsics, width: int, height: int) -> np.ndarray:
    """Camera-frame landmarks without depth: world landmarks translated to fit the image.

    Solves ``fx (X_i + tx) = (u_i - cx) (Z_i + tz)`` and the same for y, for ``t`` by linear
    least squares per frame (42 equations, 3 unknowns). Vectorised over frames.

    Parameters
    ----------
    image, world : ndarray of shape (n, 21, 3)

    Returns
    -------
    ndarray of shape (n, 21, 3)
        ``world + t``; NaN for frames without a hand.
    """
    out = np.full_like(world, np.nan)
    ok = np.isfinite(image).all(axis=(1, 2)) & np.isfinite(world).all(axis=(1, 2))
    if not ok.any():
        return out
    u = image[ok, :, 0] * width - intr.cx
    v = image[ok, :, 1] * height - intr.cy
    X, Y, Z = (world[ok, :, k] for k in range(3))
    m = int(ok.sum())
    A = np.zeros((m, 2 * N_LANDMARKS, 3))
    b = np.zeros((m, 2 * N_LANDMARKS))
    A[:, :N_LANDMARKS, 0] = intr.fx
    A[:, :N_LANDMARKS, 2] = -u
    b[:, :N_LANDMARKS] = u * Z - intr.fx * X
    A[:, N_LANDMARKS:, 1] = intr.fy
    A[:, N_LANDMARKS:, 2] = -v
    b[:, N_LANDMARKS:] = v * Z - intr.fy * Y
    At = A.transpose(0, 2, 1)
    t = np.linalg.solve(At @ A, (At @ b[..., None]))[..., 0]  # (m, 3) normal equations
    out[ok] = world[ok] + t[:, None, :]
    return out


def bone_length_stats(image: np.ndarray, width: int, height: int) -> dict:
    """Per-bone lengths in pixels of MediaPipe image landmarks over a clip.

    The 3-D pixel length uses MediaPipe's z, which is in the scale of x (``z * width``), so a
    bone turning towards the camera keeps its length. Returns per-bone medians and the
    interquartile range over the median (a robust coefficient of variation), over the frames
    with a hand.

    Parameters
    ----------
    image : ndarray of shape (n, 21, 3)
    """
    found = np.isfinite(image[:, 0, 0])
    px = image[found] * np.array([width, height, width])
    a, b = np.array(BONES).T
    lengths = np.linalg.norm(px[:, a] - px[:, b], axis=2)  # (frames, 20)
    if lengths.shape[0] == 0:
        return {"frames": 0}
    q1, med, q3 = np.percentile(lengths, [25, 50, 75], axis=0)
    return {
        "frames": int(found.sum()),
        "median_px": med.tolist(),
        "iqr_over_median": ((q3 - q1) / med).tolist(),
    }
