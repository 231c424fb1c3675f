"""Time per frame of the video path: `python benchmarks/video_frame_time.py`.

Measured on one core (process pinned to one CPU, one OpenCV thread), 640x480 frames of a
rendered clip (150 frames, default render settings: cluttered background, depth noise, markers):

1. segmentation (skin + depth band + largest component) + marker landmarks per frame, from
   decoded frames in memory (target: at most 5 ms per frame);
2. baseline measured in the same run: bare ``cv2.VideoCapture.read`` of the same colour file
   (decoding only), and repro's ClipReader (colour + depth decoding and checks);
3. the paper's 0.33 s per frame (GeForce GT-710) for reference;
4. MediaPipe Hands' ``process`` per frame, when the optional environment exists
   (``make mediapipe-env``): on the rendered clip (no hand found: the palm detector runs on every
   frame) and on the real pianist.avi (``make pianist``; tracking mode).

Every figure is the best of ``REPEATS`` passes (mean per frame within a pass), since a shared
machine's noise only ever adds time. MediaPipe runs once (median per frame).
"""
from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from repro.run.provenance import cpu_model

ROOT = Path(__file__).resolve().parents[1]
REPEATS = 3
TARGET_S = 0.005
PAPER_S = 0.33


def main() -> int:
    import cv2

    from repro.synth.generate import GeneratorConfig, SplitPlan, generate
    from repro.video.clip import find_clips
    from repro.video.clip_stream import ClipReader
    from repro.video.markers import MarkerFinder
    from repro.video.mediapipe_backend import mediapipe_available, run_mediapipe
    from repro.video.render import render_dataset
    from repro.video.segment import segment_hand
    from repro.config.video import MarkerConfig, MediaPipeConfig, RenderConfig, SegmentConfig

    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    cv2.setNumThreads(1)
    tmp = Path(tempfile.mkdtemp(prefix="repro-bench-video-"))
    try:
        gen = GeneratorConfig(splits=SplitPlan(train_persons=1, train_videos_per_gesture=1, test_videos_per_gesture=0,
                                               people_persons=0))
        data = generate(gen, seed=0)
        render_dataset(data, tmp, cfg=RenderConfig(max_videos=1), seed=0,
                       depth_noise_coeff=gen.sensor.depth_noise_coeff, progress=False)
        clip = find_clips(tmp)[0]
        frames = [(c.copy(), d.copy()) for _, c, d in ClipReader(clip)]
        n = len(frames)
        seg_cfg = SegmentConfig()
        finder = MarkerFinder(clip.markers["colors_bgr"], clip.markers["radius_px"], cfg=MarkerConfig())

        def best(fn) -> float:
            times = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                count = fn()
                times.append((time.perf_counter() - t0) / count)
            return min(times)

        def segment_only():
            for c, d in frames:
                segment_hand(c, d, cfg=seg_cfg)
            return n

        def segment_and_markers():
            for c, d in frames:
                r = segment_hand(c, d, cfg=seg_cfg)
                if r is not None:
                    finder.find(c, d, r.bbox, intr=clip.intrinsics, depth_scale_m=clip.depth_scale_m)
            return n

        def bare_read():
            cap = cv2.VideoCapture(str(clip.color))
            k = 0
            while cap.read()[0]:
                k += 1
            cap.release()
            return k

        def clip_reader():
            return sum(1 for _ in ClipReader(clip))

        rows = [
            ("segmentation", best(segment_only)),
            ("segmentation + marker landmarks", best(segment_and_markers)),
            ("baseline: bare cv2.VideoCapture.read (FFV1 decode)", best(bare_read)),
            ("repro ClipReader (colour + depth decode, checks)", best(clip_reader)),
        ]
        mp = []
        if mediapipe_available():
            r = run_mediapipe(clip.color, MediaPipeConfig())
            mp.append((f"MediaPipe Hands, rendered clip (hand in {r.found.mean():.0%})",
                       float(np.median(r.process_s)), float(r.process_s.mean())))
            pianist = ROOT / ".cache" / "pianist" / "pianist.avi"
            if pianist.is_file():
                r = run_mediapipe(pianist, MediaPipeConfig())
                mp.append((f"MediaPipe Hands, pianist.avi ({len(r.found)} fr, hand in {r.found.mean():.1%})",
                           float(np.median(r.process_s)), float(r.process_s.mean())))
            else:
                mp.append(("MediaPipe on pianist.avi: not measured (run `make pianist`)", float("nan"), float("nan")))
        else:
            mp.append(("MediaPipe: not measured (run `make mediapipe-env`)", float("nan"), float("nan")))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print(f"video path, {n} frames 640x480, one core of {cpu_model()}, OpenCV {cv2.__version__}, best of {REPEATS}")
    print(f"{'stage':58s} {'ms/frame':>9s} {'paper 0.33 s / this':>20s}")
    for name, s in rows:
        print(f"{name:58s} {1000 * s:9.2f} {PAPER_S / s:19.0f}x")
    for name, med, mean in mp:
        if np.isfinite(med):
            print(f"{name:58s} {1000 * med:9.2f} {PAPER_S / med:19.0f}x  (median; mean {1000 * mean:.2f})")
        else:
            print(name)
    total = rows[1][1]
    print(f"\nsegmentation + markers: {1000 * total:.2f} ms/frame; target <= {1000 * TARGET_S:.0f} ms: "
          f"{'met' if total <= TARGET_S else 'NOT met'}. Paper: {1000 * PAPER_S:.0f} ms/frame on a GeForce GT-710 "
          "with its own detector; markers are not a detector, MediaPipe is the comparable figure.")
    return 0 if total <= TARGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
