"""A kinematic 21-landmark hand: wrist pose + finger curl -> landmark positions.

The hand lives in a local frame with axes ``f`` (wrist towards the middle-finger knuckle),
``l`` (lateral, towards the thumb of a right hand) and ``d = f x l`` (the back of the hand;
the palm faces ``-d``). Fingers are chains of rigid phalanges that flex in the plane of their
rest direction and ``-d``, so every bone keeps its length in every frame. A left hand is the
mirror image (``l -> -l``). Geometry is an adult hand at scale 1 (wrist to knuckles 79-86 mm,
phalanges 18-45 mm); persons scale it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["REST_BASES", "PHALANX_LENGTHS", "forward_kinematics", "rotation_matrices", "bone_lengths", "to_frames"]

_DEG = np.pi / 180.0

# Knuckle (MCP; CMC for the thumb) positions in the local frame (f, l, d), metres.
REST_BASES = np.array(
    [
        [0.030, 0.022, -0.010],  # thumb CMC
        [0.082, 0.024, 0.000],  # index MCP
        [0.086, 0.004, 0.000],  # middle MCP
        [0.080, -0.015, 0.000],  # ring MCP
        [0.072, -0.032, 0.000],  # pinky MCP
    ]
)
# Three bones per finger (thumb: metacarpal, proximal, distal), metres.
PHALANX_LENGTHS = np.array(
    [
        [0.040, 0.032, 0.026],
        [0.040, 0.024, 0.019],
        [0.045, 0.028, 0.020],
        [0.042, 0.027, 0.020],
        [0.033, 0.020, 0.018],
    ]
)
# Rest direction of each finger in the f-l plane (splay), and the thumb's spread.
_SPLAY = np.array([40.0, 8.0, 1.0, -6.0, -13.0]) * _DEG
# Joint flexion at full curl (curl = 1): the thumb's CMC/MCP/IP, then MCP/PIP/DIP of the four
# fingers, which all curl alike.
_FULL_FLEX = np.array([[30.0, 45.0, 60.0]] + [[90.0, 100.0, 65.0]] * 4) * _DEG


def _finger_planes() -> tuple[np.ndarray, np.ndarray]:
    """Unit rest direction ``u`` and flexion direction ``w`` (u perpendicular) per finger."""
    u = np.stack([np.cos(_SPLAY), np.sin(_SPLAY), np.zeros(5)], axis=1)
    u[0] = u[0] + np.array([0.0, 0.0, -0.25])  # the thumb points a little palm-wards
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.tile(np.array([0.0, 0.0, -1.0]), (5, 1))  # fingers curl towards the palm
    w[0] = np.array([0.0, -0.6, -0.8])  # the thumb curls across the palm
    w -= np.sum(w * u, axis=1, keepdims=True) * u
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    return u, w


_U, _W = _finger_planes()


def bone_lengths(scale: np.ndarray | float = 1.0) -> np.ndarray:
    """Lengths of the 20 bones in :data:`repro.data.schema.BONES` order for a hand of ``scale``.

    Returns an array of shape ``(20,)`` or ``(n, 20)`` for an array of scales.
    """
    root = np.linalg.norm(REST_BASES, axis=1)[:, None]
    per_finger = np.concatenate([root, PHALANX_LENGTHS], axis=1)  # (5, 4)
    lengths = per_finger.reshape(-1)
    return np.multiply.outer(np.asarray(scale, dtype=float), lengths)


def rotation_matrices(rotvec: np.ndarray, *, axis: int = -1) -> np.ndarray:
    """Rodrigues' formula, vectorised: rotation vectors -> 3x3 rotation matrices.

    ``rotvec`` holds the 3 components along ``axis``; the two matrix axes replace it, so
    ``(n, 3)`` gives ``(n, 3, 3)`` and, with ``axis=1``, ``(n, 3, t)`` gives ``(n, 3, 3, t)``
    (time last keeps numpy's inner loops long).
    """
    rotvec = np.moveaxis(np.asarray(rotvec, dtype=float), axis, 0)
    theta = np.sqrt(np.sum(rotvec * rotvec, axis=0))
    small = theta < 1e-12
    k = rotvec / np.where(small, 1.0, theta)
    s = np.where(small, 0.0, np.sin(theta))
    c = np.where(small, 0.0, 1.0 - np.cos(theta))
    kx, ky, kz = k
    # R = I + s K + c K^2 written out per entry (K is the cross-product matrix of k).
    out = np.empty((3, 3) + theta.shape)
    out[0, 0] = 1.0 - c * (ky * ky + kz * kz)
    out[1, 1] = 1.0 - c * (kx * kx + kz * kz)
    out[2, 2] = 1.0 - c * (kx * kx + ky * ky)
    out[0, 1] = c * kx * ky - s * kz
    out[1, 0] = c * kx * ky + s * kz
    out[0, 2] = c * kx * kz + s * ky
    out[2, 0] = c * kx * kz - s * ky
    out[1, 2] = c * ky * kz - s * kx
    out[2, 1] = c * ky * kz + s * kx
    axis = axis % (rotvec.ndim)
    return np.moveaxis(out, (0, 1), (axis, axis + 1))


def forward_kinematics(
    wrist: np.ndarray,
    rotation: np.ndarray,
    curl: np.ndarray,
    *,
    scale: np.ndarray,
    handedness: np.ndarray,
    finger_bones: np.ndarray | None = None,
    palm_bones: np.ndarray | None = None,
) -> np.ndarray:
    """Landmark positions of ``n`` hands over ``t`` frames, computed with time as the last axis.

    Parameters
    ----------
    wrist : ndarray of shape (n, 3, t)
        Wrist position in the camera frame, metres.
    rotation : ndarray of shape (n, 3, 3, t)
        Local-to-camera rotation; its columns are the ``f, l, d`` axes in camera coordinates.
    curl : ndarray of shape (n, 5, t)
        Finger curl, 0 (straight) to 1 (fist), thumb first.
    scale : ndarray of shape (n,)
        Hand size relative to the reference geometry.
    handedness : ndarray of shape (n,)
        +1 for a right hand, -1 for a left hand (mirrored lateral axis).
    finger_bones : ndarray of shape (n, 5, 3), optional
        The person's anatomy: each phalanx's length relative to :data:`PHALANX_LENGTHS`
        (None: the reference proportions).
    palm_bones : ndarray of shape (n, 5), optional
        Each wrist-to-knuckle vector's length relative to :data:`REST_BASES` (None: reference).

    Returns
    -------
    ndarray of shape (n, 21, 3, t)
        Landmarks in MediaPipe order, camera frame, metres (time last; see :func:`to_frames`).
    """
    n, _, t = curl.shape
    # Each finger flexes in the plane spanned by its rest direction u and flexion direction w,
    # so joint j sits at base + a_j u + b_j w with a_j = sum L_i cos(phi_i), b_j = sum L_i sin(phi_i).
    # Rotating the three vectors (base, u, w) instead of all 21 points keeps this cheap.
    s = np.ones((n, 1, 3)) * scale[:, None, None]
    s[:, 0, 1] *= handedness
    vectors = np.concatenate([REST_BASES, _U, _W])[None] * s  # (n, 15, 3): bases, u, w
    if palm_bones is not None:
        vectors[:, :5] *= palm_bones[:, :, None]
    rotated = np.einsum("nijt,nmj->nmit", rotation, vectors, optimize=True)  # (n, 15, 3, t)
    base, u, w = rotated[:, :5], rotated[:, 5:10], rotated[:, 10:]

    phi = curl[:, :, None, :] * _FULL_FLEX[None, :, :, None]  # (n, 5, 3 joints, t)
    phi[:, :, 1] += phi[:, :, 0]
    phi[:, :, 2] += phi[:, :, 1]
    lengths = PHALANX_LENGTHS[None, :, :, None]
    if finger_bones is not None:
        lengths = lengths * finger_bones[..., None]
    a = np.cos(phi)
    a *= lengths
    b = np.sin(phi, out=phi)
    b *= lengths
    for coef in (a, b):
        coef[:, :, 1] += coef[:, :, 0]
        coef[:, :, 2] += coef[:, :, 1]

    out = np.empty((n, 21, 3, t))
    out[:, 0] = wrist
    fingers = out[:, 1:].reshape(n, 5, 4, 3, t)  # a view: splitting one axis never copies
    anchor = np.add(base, wrist[:, None], out=base)  # (n, 5, 3, t)
    fingers[:, :, 0] = anchor
    joints = fingers[:, :, 1:]  # (n, 5, 3 joints, 3 coords, t)
    np.multiply(a[:, :, :, None, :], u[:, :, None, :, :], out=joints)
    joints += b[:, :, :, None, :] * w[:, :, None, :, :]
    joints += anchor[:, :, None, :, :]
    return out


def to_frames(points: np.ndarray) -> np.ndarray:
    """``(n, 21, 3, t)`` time-last landmarks -> the ``(n, t, 21, 3)`` layout used everywhere else."""
    return np.ascontiguousarray(points.transpose(0, 3, 1, 2))
