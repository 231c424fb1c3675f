"""Recognition speed and harness overhead: `python benchmarks/recognition.py`.

Baseline ("bare script"): the same experiment written directly against numpy and
scikit-learn in this process -- np.var features, z-score with training statistics,
``sklearn.mixture.GaussianMixture`` (K=4, full, same init), predict and a majority vote.

Measured against it, in the same run:

1. recognition of one clip (features + normalise + vote) with repro's estimator vs the bare
   code (target: at most 0.5 ms per clip);
2. feature extraction: repro's NaN-aware variance vs ``np.var`` on the same array (target: at
   least half of np.var's throughput), with and without missing detections;
3. harness overhead: the whole ``repro run`` command (subprocess, Hydra, all stages, files)
   vs the bare script as a subprocess (target: at most 2 s more).
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from repro.features import PointNormaliser, landmark_features
from repro.evaluation.metrics import best_time
from repro.model.classifier import GestureGMMClassifier
from repro.synth import GeneratorConfig, generate

ROOT = Path(__file__).resolve().parents[1]

BARE = textwrap.dedent(
    """
    import numpy as np
    from sklearn.mixture import GaussianMixture
    from repro.synth import GeneratorConfig, generate
    data = generate(GeneratorConfig(), seed=0)
    train = (data.meta["split"] == "train").to_numpy()
    f = np.nanvar(data.landmarks, axis=1)
    pts = f[train].reshape(-1, 3)
    mu, sd = pts.mean(0), pts.std(0)
    z = (f - mu) / sd
    gm = GaussianMixture(4, random_state=0).fit(z[train].reshape(-1, 3))
    comp = gm.predict(z.reshape(-1, 3)).reshape(len(z), 21)
    votes = np.array([np.bincount(c, minlength=4).argmax() for c in comp])
    print(len(votes))
    """
)


def _bare_recognise(gm, mu, sd, clips):
    f = clips.var(axis=1) if not np.isnan(clips).any() else np.nanvar(clips, axis=1)
    comp = gm.predict(((f - mu) / sd).reshape(-1, 3)).reshape(len(clips), 21)
    return np.array([np.bincount(c, minlength=4).argmax() for c in comp])


def main() -> None:
    from sklearn.mixture import GaussianMixture

    data = generate(GeneratorConfig(), seed=0)
    meta = data.meta
    train = (meta["split"] == "train").to_numpy()
    y = meta["gesture"].to_numpy()
    feats = landmark_features(data.landmarks)
    norm = PointNormaliser().fit(feats[train])
    clf = GestureGMMClassifier(random_state=0).fit(norm.transform(feats[train]), y[train])
    pts = feats[train].reshape(-1, 3)
    mu, sd = pts.mean(0), pts.std(0)
    gm = GaussianMixture(4, random_state=0).fit(((feats[train] - mu) / sd).reshape(-1, 3))

    clips = data.landmarks[meta["split"].to_numpy() == "people"]
    n = len(clips)
    ours = best_time(lambda: clf.predict(norm.transform(landmark_features(clips))), repeats=20) / n
    bare = best_time(lambda: _bare_recognise(gm, mu, sd, clips), repeats=20) / n
    one = best_time(lambda: clf.predict(norm.transform(landmark_features(clips[:1]))), repeats=50)
    print(f"1. recognition per clip (batch of {n}): repro {ours * 1e3:.3f} ms vs bare {bare * 1e3:.3f} ms "
          f"-> ratio {ours / bare:.2f}; target <= 0.5 ms: {'met' if ours <= 5e-4 else 'NOT met'}")
    print(f"   a single clip on its own: {one * 1e3:.3f} ms (per-call overhead included)")

    big = np.ascontiguousarray(np.concatenate([data.landmarks] * 4))
    clean = np.nan_to_num(big, nan=0.5)
    for label, arr in (("without NaN", clean), ("with NaN (dropouts)", big)):
        # Interleaved rounds, best of each: the machine is shared and load comes and goes.
        t_ours = t_var = t_nanvar = float("inf")
        for _ in range(8):
            t_ours = min(t_ours, best_time(lambda: landmark_features(arr), repeats=1))
            t_var = min(t_var, best_time(lambda: np.var(arr, axis=1), repeats=1))
            t_nanvar = min(t_nanvar, best_time(lambda: np.nanvar(arr, axis=1), repeats=1))
        print(f"2. variance features {label}: repro {arr.nbytes / t_ours / 2**30:.2f} GiB/s, np.var on the same "
              f"array {arr.nbytes / t_var / 2**30:.2f} GiB/s -> ratio {t_var / t_ours:.2f} (target >= 0.5); "
              f"np.nanvar's ratio {t_var / t_nanvar:.2f}")

    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONWARNINGS="ignore")
        exe = Path(sys.executable)
        t_bare = t_repro = float("inf")
        for i in range(3):  # interleaved, best of 3
            # a fresh run directory each time: repro refuses one that holds another run's files
            repro_cmd = [str(exe.with_name("repro")), "run", f"hydra.run.dir={tmp}/run{i}",
                         "tracking=none"]  # tracking is measured by its own benchmark
            t0 = time.perf_counter()
            subprocess.run([str(exe), "-c", BARE], check=True, capture_output=True, env=env)
            t_bare = min(t_bare, time.perf_counter() - t0)
            t0 = time.perf_counter()
            subprocess.run(repro_cmd, check=True, capture_output=True, env=env, cwd=tmp)
            t_repro = min(t_repro, time.perf_counter() - t0)
    print(f"3. `repro run` (all stages, baselines, claims, files) {t_repro:.2f} s vs bare script {t_bare:.2f} s "
          f"-> overhead {t_repro - t_bare:+.2f} s (target <= 2 s: {'met' if t_repro - t_bare <= 2 else 'NOT met'}), "
          f"ratio {t_repro / t_bare:.2f}")


if __name__ == "__main__":
    main()
