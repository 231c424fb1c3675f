"""Feature-only generation in one compiled pass: kinematics, sensor and variance per landmark.

Streaming features of many videos (``generate_variance_features``) does not need the frames,
only their variance. The numpy path (:func:`repro.synth.generate.generate` then
:func:`repro.features.landmark_features`) materialises ``(n, t, 21, 3)`` arrays through a dozen
passes; here a numba kernel walks each video's frames once, computes the 21 landmarks (the
formulas of :func:`repro.synth.hand.forward_kinematics`; the resting pose is folded into the
hand's vectors once per video instead of into every frame's rotation), adds the same noise
draws the sensor model would, quantises, skips the same dropouts, and accumulates each
landmark's shifted sums for its variance. The random numbers are drawn with numpy in the same
order as the numpy path, so both paths see the same draws and landmarks equal to rounding
(after the 0.01 mm quantisation, identical but for values within rounding error of a quantum
boundary); their variances agree to 1e-9 relative (tests). Configurations with outlier
frames fall back to the numpy path.
"""
from __future__ import annotations

import numpy as np

from repro.synth.hand import PHALANX_LENGTHS, REST_BASES, _FULL_FLEX, _U, _W
from repro.synth.sensor import SensorConfig, correlated_noise, draw_dropouts

__all__ = ["variance_features_kernel", "chunk_variance_features"]

_VECTORS = np.concatenate([REST_BASES, _U, _W])  # (15, 3): knuckles, rest directions, flexion directions
# Finger k flexes like finger k - 1 (then equal curls give equal joint angles).
_SAME_FLEX = np.array([False] + [bool(np.array_equal(_FULL_FLEX[k], _FULL_FLEX[k - 1])) for k in range(1, 5)])


def _kernel():
    # Compiled on first use (cached on disk by numba), so importing repro stays cheap.
    from numba import njit

    @njit(cache=True, nogil=True)
    def kernel(wrist, rotvec, curl, vectors, flex, same_flex, lengths, noise, ar, c_ar, has_ar, frame_drop, lm_drop,
               c_xy, c_z, jitter2, steps, divisor, quantize, counts, out):
        n, _, t = curl.shape
        cos0 = cos1 = cos2 = sin0 = sin1 = sin2 = 0.0
        rv = np.empty((15, 3))
        R = np.empty((3, 3))
        pts = np.empty((3, 21))  # coordinate-major: the per-landmark loops below vectorise
        shift = np.empty((3, 21))
        s1 = np.empty((3, 21))
        s2 = np.empty((3, 21))
        cnt = np.empty(21)
        keep = np.empty(21)
        sig = np.empty((3, 21))
        for v in range(n):
            # Shifted sums, shift = the noise-free position in frame 0 (in output units): one
            # pass, no division per sample, accurate because shifted values are small.
            s1[:] = 0.0
            s2[:] = 0.0
            cnt[:] = 0.0
            for f in range(t):
                if f > 0 and frame_drop[v, f]:
                    continue
                # The frame's motion rotation, Rodrigues' formula as repro.synth.hand.rotation_matrices.
                x, y, z = rotvec[v, 0, f], rotvec[v, 1, f], rotvec[v, 2, f]
                theta = np.sqrt(x * x + y * y + z * z)
                if theta < 1e-12:
                    kx = ky = kz = sn = cs = 0.0
                else:
                    kx, ky, kz = x / theta, y / theta, z / theta
                    sn, cs = np.sin(theta), 1.0 - np.cos(theta)
                R[0, 0] = 1.0 - cs * (ky * ky + kz * kz)
                R[1, 1] = 1.0 - cs * (kx * kx + kz * kz)
                R[2, 2] = 1.0 - cs * (kx * kx + ky * ky)
                R[0, 1] = cs * kx * ky - sn * kz
                R[1, 0] = cs * kx * ky + sn * kz
                R[0, 2] = cs * kx * kz + sn * ky
                R[2, 0] = cs * kx * kz - sn * ky
                R[1, 2] = cs * ky * kz - sn * kx
                R[2, 1] = cs * ky * kz + sn * kx
                for m in range(15):
                    for i in range(3):
                        rv[m, i] = R[i, 0] * vectors[v, m, 0] + R[i, 1] * vectors[v, m, 1] + R[i, 2] * vectors[v, m, 2]
                for i in range(3):
                    pts[i, 0] = wrist[v, i, f]
                c_prev = np.nan
                for k in range(5):
                    c = curl[v, k, f]
                    # The four fingers usually share one curl and one flexion profile: their
                    # joint angles' cos/sin are then computed once.
                    if not (c == c_prev and same_flex[k]):
                        phi0 = c * flex[k, 0]
                        phi1 = phi0 + c * flex[k, 1]
                        phi2 = phi1 + c * flex[k, 2]
                        cos0, cos1, cos2 = np.cos(phi0), np.cos(phi1), np.cos(phi2)
                        sin0, sin1, sin2 = np.sin(phi0), np.sin(phi1), np.sin(phi2)
                    c_prev = c
                    a0 = cos0 * lengths[v, k, 0]
                    a1 = a0 + cos1 * lengths[v, k, 1]
                    a2 = a1 + cos2 * lengths[v, k, 2]
                    b0 = sin0 * lengths[v, k, 0]
                    b1 = b0 + sin1 * lengths[v, k, 1]
                    b2 = b1 + sin2 * lengths[v, k, 2]
                    j = 1 + 4 * k
                    for i in range(3):
                        anchor = rv[k, i] + wrist[v, i, f]
                        u = rv[5 + k, i]
                        w = rv[10 + k, i]
                        pts[i, j] = anchor
                        pts[i, j + 1] = (a0 * u + b0 * w) + anchor
                        pts[i, j + 2] = (a1 * u + b1 * w) + anchor
                        pts[i, j + 3] = (a2 * u + b2 * w) + anchor
                if f == 0:
                    for i in range(3):
                        for l in range(21):
                            shift[i, l] = np.rint(pts[i, l] * steps) if quantize else pts[i, l]
                    if frame_drop[v, 0]:
                        continue
                for l in range(21):
                    keep[l] = 0.0 if lm_drop[v, l, f] else 1.0
                    z2 = max(pts[2, l], 0.05)
                    z2 = z2 * z2
                    sig[0, l] = np.sqrt(z2 * c_xy + jitter2)
                    sig[2, l] = np.sqrt((z2 * z2) * c_z + jitter2)
                    sig[1, l] = sig[0, l]
                    cnt[l] += keep[l]
                # Coordinate-major inner loops over the 21 landmarks (long enough to vectorise).
                for i in range(3):
                    for l in range(21):
                        x = pts[i, l] + np.float64(np.float32(np.float64(noise[v, l, i, f]) * sig[i, l]))
                        if has_ar and i < 2:
                            x = x + ar[v, l, i, f] * (max(pts[2, l], 0.05) * c_ar)
                        if quantize:
                            # Accumulate in quantum units: the reported value is k / divisor with
                            # k = rint(x * steps) an integer, so the sums are exact.
                            x = np.rint(x * steps)
                        d = (x - shift[i, l]) * keep[l]
                        s1[i, l] += d
                        s2[i, l] += d * d
            unit2 = 1.0 / (divisor * divisor) if quantize else 1.0
            for l in range(21):
                counts[v, l] = cnt[l]
                for i in range(3):
                    if cnt[l] > 0:
                        m = s1[i, l] / cnt[l]
                        out[v, l, i] = max(s2[i, l] / cnt[l] - m * m, 0.0) * unit2
                    else:
                        out[v, l, i] = np.nan

    return kernel


_COMPILED = None


def variance_features_kernel():
    """The compiled kernel (compiled once per process, from numba's on-disk cache when present)."""
    global _COMPILED
    if _COMPILED is None:
        _COMPILED = _kernel()
    return _COMPILED


def chunk_variance_features(kin, sensor: SensorConfig, difficulty: float, rng: np.random.Generator):
    """Variance features ``(n, 21, 3)`` and valid-frame counts ``(n, 21)`` of one chunk.

    ``kin`` is the chunk's true hand motion (time-last arrays, as the numpy path builds them);
    ``rng`` must be in the state the numpy sensor model would find it in.
    """
    n, _, t = kin.curl.shape
    # The numpy sensor's draws, in its order: noise, correlated noise, then dropouts (outliers are
    # not supported here).
    noise = rng.standard_normal((n, 21, 3, t), dtype=np.float32)
    ar = correlated_noise(rng, sensor, difficulty, n=n, t=t)
    has_ar = ar is not None
    if not has_ar:
        ar = np.zeros((1, 1, 2, 1))
    frames, landmarks = draw_dropouts(rng, sensor, difficulty, n=n, t=t)
    frame_drop = np.zeros((n, t), dtype=np.bool_)
    lm_drop = np.zeros((n, 21, t), dtype=np.bool_)
    if frames is not None:
        frame_drop[frames] = True
    if landmarks is not None:
        lm_drop[landmarks] = True
    s = np.ones((n, 1, 3)) * kin.scale[:, None, None]
    s[:, 0, 1] *= kin.handedness
    # The resting pose is folded into the hand's vectors once per video, so the kernel applies
    # only the per-frame motion rotation (the numpy path composes the two rotations first).
    hand = _VECTORS[None] * s
    if kin.palm_bones is not None:
        hand[:, :5] *= kin.palm_bones[:, :, None]
    vectors = np.einsum("nkj,nmj->nmk", kin.rest, hand)
    # Phalanx lengths per video (the persons' anatomy), contiguous so the kernel has one signature.
    lengths = np.ascontiguousarray(np.broadcast_to(
        PHALANX_LENGTHS if kin.finger_bones is None else PHALANX_LENGTHS * kin.finger_bones, (n, 5, 3)))
    quantum = sensor.quantum_m
    steps = 1.0 / quantum if quantum > 0 else 1.0
    divisor = float(round(steps)) if abs(steps - round(steps)) < 1e-9 else steps
    counts = np.empty((n, 21))
    out = np.empty((n, 21, 3))
    variance_features_kernel()(
        kin.wrist, kin.rotvec, kin.curl,
        vectors, _FULL_FLEX, _SAME_FLEX, lengths, noise, ar, difficulty * sensor.ar_noise_px / sensor.focal_px, has_ar,
        frame_drop, lm_drop,
        (difficulty * sensor.xy_noise_px / sensor.focal_px) ** 2, (difficulty * sensor.depth_noise_coeff) ** 2,
        (difficulty * sensor.detector_jitter_m) ** 2, steps, divisor, quantum > 0, counts, out,
    )
    return out, counts
