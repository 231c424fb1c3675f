"""What a RealSense-class RGB-D camera plus a landmark detector make of the true hand.

* x-y: the detector's pixel jitter, ``xy_noise_px`` pixels at focal length ``focal_px``,
  i.e. ``xy_noise_px * z / focal_px`` metres (larger further away);
* x-y, with memory: the tracker's temporally correlated error, an AR(1) process per landmark
  and image axis with lag-1 coefficient ``ar_coef`` and stationary s.d. ``ar_noise_px`` pixels
  (off by default; it makes bone lengths err persistently from frame to frame, as a tracking
  detector's do, where the white jitter does not);
* z: stereo depth noise growing with the square of the distance, ``depth_noise_coeff * z**2``
  metres (about 2.9 mm at 0.6 m for the default), plus the detector's own 3-D jitter;
* dropouts: a whole frame (hand not found) or a single landmark missing, written as NaN; and,
  off by default, a hand not yet / no longer found at a clip's start or end (a run of 1 to
  ``edge_dropout_frames`` frames with probability ``edge_dropout`` per end);
* optional outlier frames: one landmark's depth jumps (a depth hole or edge pixel);
* quantisation of the reported coordinates to ``quantum_m``.

``difficulty`` multiplies every noise level and probability together (0 = a perfect sensor).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from repro.bounds import bounded, probability
from repro.errors import ConfigError

__all__ = ["SensorConfig", "apply_sensor", "draw_dropouts", "correlated_noise"]


@dataclass
class SensorConfig:
    """Noise model of the depth camera and landmark detector (see module docstring)."""

    xy_noise_px: float = bounded(1.5, ge=0)
    ar_noise_px: float = bounded(0.0, ge=0)
    """Stationary s.d. (pixels) of the correlated image-plane error (0 = none)."""
    ar_coef: float = bounded(0.0, ge=0, lt=1, text="a number in [0, 1)")
    """Lag-1 coefficient per frame of that error, in [0, 1)."""
    focal_px: float = bounded(615.0, gt=0)
    depth_noise_coeff: float = bounded(0.008, ge=0)
    detector_jitter_m: float = bounded(0.0015, ge=0)
    frame_dropout: float = probability(0.01)
    landmark_dropout: float = probability(0.005)
    edge_dropout: float = probability(0.0)
    """Probability, per clip end, of a run of frames without the hand there (0 = none)."""
    edge_dropout_frames: int = bounded(3, ge=1)
    """Longest such run; its length is uniform on 1..edge_dropout_frames."""
    outlier_prob: float = probability(0.0)
    outlier_scale_m: float = bounded(0.05, ge=0)
    quantum_m: float = bounded(1e-5, ge=0, le=0.01)
    """Resolution of the reported coordinates (m); a centimetre or more would erase the hand's shape."""


def apply_sensor(
    points: np.ndarray, cfg: SensorConfig, difficulty: float, rng: np.random.Generator
) -> np.ndarray:
    """Noisy, partly missing observations of true landmarks.

    Parameters
    ----------
    points : ndarray of shape (n, 21, 3, t)
        True camera-frame landmarks in metres, time last (as
        :func:`repro.synth.hand.forward_kinematics` returns them); modified in place.
    cfg : SensorConfig
    difficulty : float
        Common multiplier of noise levels and probabilities (probabilities capped at 1).
    rng : numpy Generator

    Returns
    -------
    ndarray of shape (n, 21, 3, t)
    """
    if difficulty < 0:
        raise ConfigError(f"difficulty must be >= 0, got {difficulty}")
    n, l, _, t = points.shape
    z2 = np.maximum(points[:, :, 2], 0.05)  # a point at the lens would divide by ~0
    depth = z2.copy() if difficulty * cfg.ar_noise_px > 0 else None
    z2 *= z2
    jitter2 = (difficulty * cfg.detector_jitter_m) ** 2
    # float32 draws are faster and exact enough for millimetre noise; scaling in place
    # avoids chunk-sized temporaries (their page faults cost more than the arithmetic).
    noise = rng.standard_normal((n, l, 3, t), dtype=np.float32)
    sigma = z2 * (difficulty * cfg.xy_noise_px / cfg.focal_px) ** 2
    sigma += jitter2
    np.sqrt(sigma, out=sigma)
    noise[:, :, 0] *= sigma
    noise[:, :, 1] *= sigma
    np.multiply(z2, z2, out=sigma)
    sigma *= (difficulty * cfg.depth_noise_coeff) ** 2
    sigma += jitter2
    np.sqrt(sigma, out=sigma)
    noise[:, :, 2] *= sigma
    points += noise
    ar = correlated_noise(rng, cfg, difficulty, n=n, t=t)
    if ar is not None:
        ar *= depth[:, :, None] * (difficulty * cfg.ar_noise_px / cfg.focal_px)
        points[:, :, :2] += ar

    p_out = min(1.0, difficulty * cfg.outlier_prob)
    if p_out > 0:
        vi, ti = _bernoulli_positions(rng, (n, t), p_out)
        which = rng.integers(0, l, size=vi.size)
        points[vi, which, 2, ti] += rng.normal(0.0, cfg.outlier_scale_m, size=vi.size)

    if cfg.quantum_m > 0:
        # Dividing by the integer 1/quantum gives the double nearest the decimal value, so
        # the table stores short numbers that still read back bit-identically.
        steps = 1.0 / cfg.quantum_m
        points *= steps
        np.round(points, out=points)
        points /= round(steps) if abs(steps - round(steps)) < 1e-9 else steps

    frames, landmarks = draw_dropouts(rng, cfg, difficulty, n=n, t=t)
    if frames is not None:
        vi, ti = frames
        points[vi, :, :, ti] = np.nan
    if landmarks is not None:
        vi, li, ti = landmarks
        points[vi, li, :, ti] = np.nan
    return points


def correlated_noise(rng: np.random.Generator, cfg: SensorConfig, difficulty: float, *, n: int, t: int):
    """The correlated image-plane error in units of its s.d., ``(n, 21, 2, t)``, or None when off.

    A stationary AR(1) process per landmark and axis, ``e[0] = w[0]``,
    ``e[k] = a e[k-1] + sqrt(1 - a^2) w[k]`` with ``w`` standard normal (scipy.signal.lfilter);
    drawn right after the white noise by every generation path (so they agree).
    """
    if not difficulty * cfg.ar_noise_px > 0:
        return None
    from scipy.signal import lfilter

    a = float(cfg.ar_coef)
    b = np.sqrt(1.0 - a * a)
    shocks = rng.standard_normal((n, 21, 2, t))
    # initial state chosen so that the first output is w[0] itself (a stationary start)
    return lfilter([b], [1.0, -a], shocks, axis=-1, zi=(1.0 - b) * shocks[..., :1])[0]


def draw_dropouts(rng: np.random.Generator, cfg: SensorConfig, difficulty: float, *, n: int, t: int):
    """Positions of missing frames ``(video, frame)`` and landmarks ``(video, landmark, frame)``.

    Drawn after the noise (white, then correlated), in this order, by every generation path (so they agree); each is
    None where the probability is 0.
    """
    p_frame = min(1.0, difficulty * cfg.frame_dropout)
    p_landmark = min(1.0, difficulty * cfg.landmark_dropout)
    p_edge = min(1.0, difficulty * cfg.edge_dropout)
    frames = _bernoulli_positions(rng, (n, t), p_frame) if p_frame > 0 else None
    landmarks = _bernoulli_positions(rng, (n, 21, t), p_landmark) if p_landmark > 0 else None
    if p_edge > 0:  # drawn last, and only when on: datasets without it keep their streams
        hit = rng.random((n, 2)) < p_edge
        run = rng.integers(1, cfg.edge_dropout_frames + 1, size=(n, 2))
        mask = np.zeros((n, t), dtype=bool)
        if frames is not None:
            mask[frames] = True
        k = np.arange(t)
        mask |= hit[:, :1] & (k[None, :] < run[:, :1])
        mask |= hit[:, 1:] & (k[None, :] >= t - run[:, 1:])
        frames = np.nonzero(mask)
    return frames, landmarks


def _bernoulli_positions(rng: np.random.Generator, shape: tuple[int, ...], p: float):
    """Indices of the cells of ``shape`` hit by independent events of probability ``p``.

    Drawing the number of hits and then their positions costs O(hits) instead of one uniform
    per cell; positions are sampled without replacement, so this is exact Bernoulli sampling.
    """
    total = int(np.prod(shape))
    if p >= 1.0:
        flat = np.arange(total)
    else:
        count = rng.binomial(total, p)
        flat = np.sort(rng.choice(total, size=count, replace=False)) if count else np.empty(0, np.int64)
    return np.unravel_index(flat, shape)
