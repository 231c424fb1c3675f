"""The four gestures as motion programs with the paper's dominant axes (its Fig. 4).

=========  =====================================================  ===============
gesture    motion                                                  dominant axes
=========  =====================================================  ===============
wave       open hand, palm to the camera, swung side to side       x-y
pick       palm down: reach down, close the fingers, lift          y
stack      pick, carry across and away from the camera, place      x-y-z
push       open palm moved towards the camera and back             z
=========  =====================================================  ===============

Each program maps clip time to a wrist displacement, a wrist rotation and finger curl. Motion
happens inside an active window ``[onset, onset + duration]``; before and after, the hand is
at rest, and every keyframe segment is a minimum-jerk blend, so trajectories are smooth and
start and end with zero velocity. Camera frame: x right, y down, z away from the camera.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["GESTURE_PROGRAMS", "BASE_ORIENTATIONS", "BASE_DURATION_S", "Motion", "min_jerk"]

_DEG = np.pi / 180.0


@dataclass
class Motion:
    """Trajectories of ``n`` videos over ``t`` frames.

    Attributes
    ----------
    offset : ndarray of shape (n, t, 3)
        Wrist displacement from the start position, camera frame, metres.
    rotvec : ndarray of shape (n, t, 3)
        Wrist rotation (axis * angle, camera frame) applied on top of the base orientation.
    curl : ndarray of shape (n, t, 5)
        Finger curl, 0 straight to 1 fist, thumb first.
    """

    offset: np.ndarray
    rotvec: np.ndarray
    curl: np.ndarray


def min_jerk(tau: np.ndarray) -> np.ndarray:
    """Minimum-jerk blend 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1] (zero velocity at both ends)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def _keyframes(u: np.ndarray, knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Piecewise minimum-jerk path through keyframes.

    ``u`` (n, t) is the phase in [0, 1], ``knots`` (k,) increasing phases from 0 to 1 and
    ``values`` (n, k, c) the per-video keyframe values. Returns (n, t, c).
    """
    seg = np.clip(np.searchsorted(knots, u, side="right") - 1, 0, len(knots) - 2)
    lo, hi = knots[seg], knots[seg + 1]
    s = min_jerk((u - lo) / (hi - lo))[..., None]
    rows = np.arange(u.shape[0])[:, None]
    start = values[rows, seg]
    end = values[rows, seg + 1]
    return start + (end - start) * s


def _envelope(u: np.ndarray, ramp: float = 0.15) -> np.ndarray:
    """Smooth 0 -> 1 -> 0 window over the active phase."""
    return min_jerk(u / ramp) * min_jerk((1.0 - u) / ramp)


def _zeros(n: int, t: int, c: int) -> np.ndarray:
    return np.zeros((n, t, c))


def _wave(u, p) -> Motion:
    n, t = u.shape
    env = _envelope(u)
    cycles = p["wave_cycles"][:, None]
    phase = 2.0 * np.pi * cycles * u
    amp = p["amplitude"][:, None]
    offset = np.empty((n, t, 3))
    offset[..., 0] = 0.085 * amp * env * np.sin(phase) * p["side"][:, None]
    offset[..., 1] = 0.030 * amp * env * np.sin(phase) ** 2  # arc: lower at the extremes
    offset[..., 2] = 0.008 * amp * env * np.sin(phase + 0.7)
    rotvec = _zeros(n, t, 3)
    rotvec[..., 2] = 25.0 * _DEG * amp * env * np.sin(phase) * p["side"][:, None]
    curl = np.broadcast_to(p["rest_curl"][:, None, None] * 0.5, (n, t, 5)).copy()
    return Motion(offset, rotvec, curl)


_PICK_KNOTS = np.array([0.0, 0.30, 0.45, 0.60, 0.90, 1.0])


def _pick(u, p) -> Motion:
    n, t = u.shape
    amp = p["amplitude"][:, None]
    down = np.array([0.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    values = np.zeros((n, len(_PICK_KNOTS), 4))
    values[..., 1] = 0.150 * amp * down  # y: down to the object and back up
    values[..., 2] = -0.030 * amp * down  # z: a little reach
    values[..., 3] = 10.0 * _DEG * down  # pitch of the wrist while reaching
    path = _keyframes(u, _PICK_KNOTS, values)
    offset = path[..., :3]
    rotvec = _zeros(n, t, 3)
    rotvec[..., 0] = path[..., 3]
    grip = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0])
    curl = _grip_curl(u, _PICK_KNOTS, grip, p)
    return Motion(offset, rotvec, curl)


_STACK_KNOTS = np.array([0.0, 0.15, 0.25, 0.35, 0.60, 0.72, 0.82, 1.0])


def _stack(u, p) -> Motion:
    n, t = u.shape
    amp = p["amplitude"][:, None]
    values = np.zeros((n, len(_STACK_KNOTS), 4))
    values[..., 0] = 0.180 * amp * p["side"][:, None] * np.array([0, 0, 0, 0, 1, 1, 1, 1])
    values[..., 1] = amp * np.array([0.0, 0.15, 0.15, 0.0, 0.0, 0.12, 0.12, 0.0])
    values[..., 2] = 0.120 * amp * np.array([0, 0, 0, 0, 1, 1, 1, 1])
    values[..., 3] = 8.0 * _DEG * np.array([0, 1, 1, 0, 0, 1, 1, 0])
    path = _keyframes(u, _STACK_KNOTS, values)
    rotvec = _zeros(n, t, 3)
    rotvec[..., 0] = path[..., 3]
    grip = np.array([0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    curl = _grip_curl(u, _STACK_KNOTS, grip, p)
    return Motion(path[..., :3], rotvec, curl)


_PUSH_KNOTS = np.array([0.0, 0.35, 0.50, 0.85, 1.0])


def _push(u, p) -> Motion:
    n, t = u.shape
    amp = p["amplitude"][:, None]
    out = np.array([0.0, 1.0, 1.0, 0.0, 0.0])
    values = np.zeros((n, len(_PUSH_KNOTS), 4))
    values[..., 2] = -0.170 * amp * out  # towards the camera and back
    values[..., 1] = -0.012 * amp * out
    values[..., 3] = -10.0 * _DEG * out  # the wrist bends back as the palm pushes
    path = _keyframes(u, _PUSH_KNOTS, values)
    rotvec = _zeros(n, t, 3)
    rotvec[..., 0] = path[..., 3]
    curl = np.broadcast_to(p["rest_curl"][:, None, None] * 0.5, (n, t, 5)).copy()
    return Motion(path[..., :3], rotvec, curl)


def _grip_curl(u, knots, grip, p) -> np.ndarray:
    """Curl that blends from the person's rest curl to their grasp curl where ``grip`` is 1."""
    n = u.shape[0]
    g = _keyframes(u, knots, np.broadcast_to(grip[None, :, None], (n, len(knots), 1)))[..., 0]
    rest = p["rest_curl"][:, None]
    closed = p["grasp_curl"][:, None]
    curl = rest + (closed - rest) * g
    # The thumb closes less than the fingers in a pinch/power grasp.
    return np.stack([0.6 * curl] + [curl] * 4, axis=-1)


GESTURE_PROGRAMS: dict[str, Callable[[np.ndarray, dict], Motion]] = {
    "wave": _wave,
    "pick": _pick,
    "stack": _stack,
    "push": _push,
}
"""Motion program per gesture: ``program(phase (n, t), params) -> Motion``."""

BASE_DURATION_S: dict[str, float] = {"wave": 3.0, "pick": 3.0, "stack": 3.6, "push": 2.6}
"""Typical length of the active part of each gesture; persons and repetitions scale it."""


def _frame(f, l) -> np.ndarray:
    f, l = np.asarray(f, float), np.asarray(l, float)
    return np.stack([f, l, np.cross(f, l)], axis=1)


BASE_ORIENTATIONS: dict[str, np.ndarray] = {
    # palm to the camera, fingers up (-y), thumb of a right hand to +x
    "wave": _frame([0, -1, 0], [1, 0, 0]),
    "push": _frame([0, -1, 0], [1, 0, 0]),
    # palm down (+y), fingers towards the camera (-z)
    "pick": _frame([0, 0, -1], [1, 0, 0]),
    "stack": _frame([0, 0, -1], [1, 0, 0]),
}
"""Local-to-camera rotation (columns f, l, d) of each gesture's starting hand pose."""
