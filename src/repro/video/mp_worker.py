"""MediaPipe Hands over one colour video, run inside the optional ``.venv-mediapipe``.

This file is a standalone script, not part of the ``repro`` import graph: it runs under the
MediaPipe environment's interpreter (numpy<2, protobuf<5), which cannot import ``repro`` and
its numpy-2 dependencies. :mod:`repro.video.mediapipe_backend` starts it as a subprocess and
reads the ``.npz`` it writes. It imports only the standard library, numpy, cv2 and mediapipe.

Usage::

    .venv-mediapipe/bin/python mp_worker.py --video CLIP.avi --out RESULT.npz [options]

Output arrays (``n`` = frames read; NaN where no hand was found):

``image`` (n, 21, 3) float32
    MediaPipe's normalised landmarks: x / width, y / height, z relative to the wrist in
    roughly the scale of x.
``world`` (n, 21, 3) float32
    MediaPipe's metric world landmarks (metres, origin near the hand's centre).
``score`` (n,) float32
    Handedness score of the detected hand (NaN if none).
``right`` (n,) int8
    1 for a right hand, 0 for a left hand, -1 for none.
``process_s`` (n,) float64
    Wall time of ``Hands.process`` per frame (the detector alone, no decoding).
``decode_s`` (n,) float64
    Wall time of reading + colour conversion of each frame.
``info`` () str
    JSON: mediapipe version, width, height, fps, options.

Exit status: 0 on success, 3 if the video cannot be opened or has no frames (message on
stderr), 4 if MediaPipe cannot be imported. Progress goes to stderr as ``progress i n``.
The result is written to a temporary name and renamed, so a killed worker leaves no file.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--video", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--max-frames", type=int, default=0, help="0 = all frames")
    ap.add_argument("--model-complexity", type=int, default=1, choices=(0, 1))
    ap.add_argument("--min-detection-confidence", type=float, default=0.5)
    ap.add_argument("--min-tracking-confidence", type=float, default=0.5)
    ap.add_argument("--static-image-mode", action="store_true")
    ap.add_argument("--progress-every", type=int, default=100)
    args = ap.parse_args(argv)

    import numpy as np
    import cv2

    try:
        import mediapipe as mp
    except Exception as exc:  # noqa: BLE001 - any import failure means the env is broken
        print(f"cannot import mediapipe: {exc}", file=sys.stderr)
        return 4

    cap = cv2.VideoCapture(args.video)
    if not cap.isOpened():
        print(f"{args.video}: cannot open as a video", file=sys.stderr)
        return 3
    width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
    height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    fps = float(cap.get(cv2.CAP_PROP_FPS))
    announced = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    limit = args.max_frames if args.max_frames > 0 else None

    image, world, score, right, process_s, decode_s = [], [], [], [], [], []
    nan21 = np.full((21, 3), np.nan, np.float32)
    hands = mp.solutions.hands.Hands(
        static_image_mode=args.static_image_mode,
        max_num_hands=1,
        model_complexity=args.model_complexity,
        min_detection_confidence=args.min_detection_confidence,
        min_tracking_confidence=args.min_tracking_confidence,
    )
    total = limit or announced
    with hands:
        while limit is None or len(image) < limit:
            t0 = time.perf_counter()
            ok, frame = cap.read()
            if not ok:
                break
            rgb = cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
            rgb.flags.writeable = False  # lets MediaPipe use the buffer without a copy
            t1 = time.perf_counter()
            res = hands.process(rgb)
            t2 = time.perf_counter()
            decode_s.append(t1 - t0)
            process_s.append(t2 - t1)
            if res.multi_hand_landmarks:
                lm = res.multi_hand_landmarks[0].landmark
                image.append(np.array([[p.x, p.y, p.z] for p in lm], np.float32))
                wl = res.multi_hand_world_landmarks[0].landmark
                world.append(np.array([[p.x, p.y, p.z] for p in wl], np.float32))
                cls = res.multi_handedness[0].classification[0]
                score.append(cls.score)
                right.append(1 if cls.label == "Right" else 0)
            else:
                image.append(nan21)
                world.append(nan21)
                score.append(np.nan)
                right.append(-1)
            if args.progress_every and len(image) % args.progress_every == 0:
                print(f"progress {len(image)} {total}", file=sys.stderr, flush=True)
    cap.release()
    if not image:
        print(f"{args.video}: no frame could be decoded", file=sys.stderr)
        return 3

    info = {
        "mediapipe_version": mp.__version__,
        "width": width,
        "height": height,
        "fps": fps,
        "announced_frames": announced,
        "model_complexity": args.model_complexity,
        "min_detection_confidence": args.min_detection_confidence,
        "min_tracking_confidence": args.min_tracking_confidence,
        "static_image_mode": bool(args.static_image_mode),
    }
    tmp = f"{args.out}.tmp-{os.getpid()}.npz"
    try:
        np.savez(
            tmp,
            image=np.stack(image),
            world=np.stack(world),
            score=np.asarray(score, np.float32),
            right=np.asarray(right, np.int8),
            process_s=np.asarray(process_s),
            decode_s=np.asarray(decode_s),
            info=np.array(json.dumps(info)),
        )
        os.replace(tmp, args.out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
