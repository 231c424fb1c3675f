"""GIFs in the video ingest: a Pillow-made GIF read frame by frame (fast), and MediaPipe on a real
person's gesture, fingerpose@0.1.0's fingers-lq.gif (slow; `make fingers-gif`, `make mediapipe-env`)."""
from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import run_cli
from repro.errors import DataError
from repro.video.clip import find_clips, gif_fps
from repro.video.clip_stream import ClipReader
from repro.video.mediapipe_backend import mediapipe_available

ROOT = Path(__file__).resolve().parents[1]
FINGERS_GIF = ROOT / ".cache" / "fingerpose" / "fingers-lq.gif"
COLOURS = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0), (0, 255, 255)]


def _gif(path: Path, *, duration_ms: int = 50) -> Path:
    from PIL import Image

    frames = [Image.new("RGB", (32, 24), c) for c in COLOURS]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=duration_ms, loop=0)
    return path


def test_a_gif_is_a_bare_video_with_its_own_frame_rate(tmp_path):
    gif = _gif(tmp_path / "wave.gif", duration_ms=50)
    (clip,) = find_clips(gif)
    assert clip.video_id == "wave" and (clip.width, clip.height) == (32, 24)
    assert clip.fps == pytest.approx(20.0) == gif_fps(gif)
    frames = [(i, colour) for i, colour, depth in ClipReader(clip)]
    assert [i for i, _ in frames] == list(range(len(COLOURS)))
    for (_, bgr), rgb in zip(frames, COLOURS):  # OpenCV gives BGR
        np.testing.assert_allclose(bgr.reshape(-1, 3).mean(axis=0), rgb[::-1], atol=3)


def test_a_corrupt_gif_is_one_line(tmp_path):
    bad = tmp_path / "bad.gif"
    bad.write_bytes(b"GIF89a\x00garbage")
    with pytest.raises(DataError) as err:
        find_clips(bad)
    assert "bad.gif" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
@pytest.mark.skipif(not mediapipe_available(), reason="optional MediaPipe environment absent: run `make mediapipe-env`")
@pytest.mark.skipif(not FINGERS_GIF.is_file(), reason=f"{FINGERS_GIF} absent: run `make fingers-gif`")
def test_mediapipe_finds_the_real_hand_in_the_gif(tmp_path):
    out = tmp_path / "extract"
    proc = run_cli("extract", f"data.path={FINGERS_GIF}", "video.backend=mediapipe", "video.progress=false",
                   f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    manifest = json.loads((out / "manifest.json").read_text())
    table = pd.read_csv(gzip.open(out / "landmarks.csv.gz"))
    frames = table.groupby("frame")[["x", "y"]].apply(lambda f: bool(np.isfinite(f.to_numpy()).all()))
    print(f"\nfingers-lq.gif: {len(frames)} frames, hand in {frames.mean():.3f}; metrics {manifest.get('metrics')}")
    assert table["frame"].nunique() == 43 and table["landmark"].nunique() == 21
    assert frames.mean() >= 0.90
