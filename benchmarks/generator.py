"""Generator throughput and memory: `python benchmarks/generator.py [--videos N]`.

Prints videos/s of feature-only generation (150 x 21 x 3 clips streamed chunk by chunk into
variance features, one core) -- the compiled path ``generate_variance_features`` and the
generic numpy path ``generate_features(..., landmark_features)`` -- against two references
measured in the same run:

* target: the issue's 5,000 videos/s;
* baseline "noise floor": drawing only the sensor noise of the same clips with numpy's
  ``Generator.standard_normal`` (one normal per coordinate) -- the least any generator with
  per-coordinate noise must spend.

Then streams a large dataset (default 100,000 videos) and a 10x smaller one and prints the
peak traced memory of each (tracemalloc sees numpy's allocations): flat memory means the peak
does not grow with the number of videos.
"""
from __future__ import annotations

import argparse
import os
import time
import tracemalloc

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, as the target says
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from repro.features import landmark_features  # noqa: E402
from repro.synth import GeneratorConfig, SplitPlan, generate_features  # noqa: E402
from repro.synth.generate import generate_variance_features  # noqa: E402


def _config(n_videos: int) -> GeneratorConfig:
    # n_videos people-split videos: persons x 4 gestures (plus the small default train split).
    return GeneratorConfig(splits=SplitPlan(test_videos_per_gesture=0, people_persons=n_videos // 4))


def _throughput(n_videos: int, repeats: int = 3) -> tuple[float, float, int]:
    """Best videos/s of the compiled and the numpy feature-only paths (interleaved rounds)."""
    cfg = _config(n_videos)
    generate_variance_features(_config(8), seed=0)  # compile (or load numba's cache) first
    fused = generic = 0.0
    count = 0
    for _ in range(repeats):
        start = time.perf_counter()
        _, meta = generate_variance_features(cfg, seed=0)
        fused = max(fused, len(meta) / (time.perf_counter() - start))
        start = time.perf_counter()
        _, meta = generate_features(cfg, landmark_features, seed=0)
        generic = max(generic, len(meta) / (time.perf_counter() - start))
        count = len(meta)
    return fused, generic, count


def _noise_floor(n_videos: int, chunk: int = 256, repeats: int = 3) -> float:
    rng = np.random.default_rng(0)
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        for done in range(0, n_videos, chunk):
            rng.standard_normal((min(chunk, n_videos - done), 21, 3, 150), dtype=np.float32)
        best = max(best, n_videos / (time.perf_counter() - start))
    return best


def _peak_memory(n_videos: int) -> tuple[float, float, float]:
    """Peak traced memory, the memory of what is kept (features + per-video metadata), videos/s."""
    cfg = _config(n_videos)
    tracemalloc.start()
    start = time.perf_counter()
    features, meta = generate_variance_features(cfg, seed=0)
    elapsed = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    # What must be kept grows with the videos; everything else is per chunk.
    kept = features.nbytes + int(meta.memory_usage(deep=True).sum())
    return peak / 2**20, kept / 2**20, len(meta) / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--videos", type=int, default=100_000, help="videos in the memory test")
    parser.add_argument("--throughput-videos", type=int, default=4_000)
    args = parser.parse_args()

    rate, generic, n = _throughput(args.throughput_videos)
    floor = _noise_floor(n)
    print(f"feature-only generation (compiled path): {rate:,.0f} videos/s ({n} videos of 150x21x3, best of 3, 1 core)")
    print(f"  vs target 5,000 videos/s: {rate / 5000:.2f}x ({'met' if rate >= 5000 else 'NOT met'})")
    print(f"  vs baseline 'noise floor' (standard_normal only): {floor:,.0f} videos/s -> ratio {rate / floor:.2f}")
    print(f"  generic numpy path (frames, then landmark_features): {generic:,.0f} videos/s -> "
          f"compiled/numpy {rate / generic:.2f}")

    small = max(args.videos // 10, 1000)
    peak_small, kept_small, _ = _peak_memory(small)
    peak_large, kept_large, rate_large = _peak_memory(args.videos)
    print(f"memory, {small:,} videos: peak {peak_small:.1f} MiB (of which kept features + metadata {kept_small:.1f} MiB)")
    print(f"memory, {args.videos:,} videos: peak {peak_large:.1f} MiB (of which kept features + metadata "
          f"{kept_large:.1f} MiB), {rate_large:,.0f} videos/s under tracemalloc")
    print(f"  working memory beyond what is kept: {peak_small - kept_small:.1f} MiB vs "
          f"{peak_large - kept_large:.1f} MiB -> ratio {(peak_large - kept_large) / (peak_small - kept_small):.2f} "
          "(1.0 = flat)")
    all_frames = args.videos * 150 * 21 * 3 * 8 / 2**30
    print(f"  (holding all frames of {args.videos:,} videos would need {all_frames:.1f} GiB)")


if __name__ == "__main__":
    main()
