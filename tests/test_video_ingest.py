"""Bad inputs to the video path: every one is a DataError naming the file, and nothing is
written as complete."""
from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from conftest import run_cli
from video_helpers import copy_of, rendered

from repro.errors import DataError
from repro.video.clip import find_clips, read_sidecar
from repro.video.clip_stream import ClipReader, DepthWriter
from repro.video.extract import extract_landmarks
from repro.config.video import VideoConfig

QUIET = VideoConfig(progress=False)


def _first(clips):
    return sorted(clips.glob("*.clip.json"))[0]


def _consume(path):
    for info in find_clips(path):
        for _ in ClipReader(info):
            pass


def test_good_clip_streams_every_frame():
    info = read_sidecar(_first(rendered("tiny")))
    reader = ClipReader(info)
    shapes = {(c.shape, c.dtype.str, d.shape, d.dtype.str) for _, c, d in reader}
    assert reader.frames_read == info.n_frames == 8
    assert shapes == {((480, 640, 3), "|u1", (480, 640), "<u2")}


@pytest.mark.parametrize("damage", ["empty", "garbage", "truncated"])
def test_broken_colour_video(tmp_path, damage):
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(_first(clips))
    data = info.color.read_bytes()
    info.color.write_bytes({"empty": b"", "garbage": b"\x00not a video" * 500, "truncated": data[: len(data) // 2]}[damage])
    with pytest.raises(DataError) as exc:
        _consume(info.sidecar)
    assert str(info.color) in str(exc.value)


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_broken_depth_archive(tmp_path, damage):
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(_first(clips))
    data = info.depth.read_bytes()
    info.depth.write_bytes(data[: len(data) // 2] if damage == "truncated" else b"PK\x03\x04junk" * 100)
    with pytest.raises(DataError) as exc:
        _consume(info.sidecar)
    assert str(info.depth) in str(exc.value)


def test_corrupt_depth_frame(tmp_path):
    """A flipped byte inside one deflated member: the CRC check names the frame."""
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(_first(clips))
    with zipfile.ZipFile(info.depth) as z:
        member = z.getinfo("d00003.npy")
    raw = bytearray(info.depth.read_bytes())
    pos = member.header_offset + 30 + len(member.filename) + member.compress_size // 2
    raw[pos] ^= 0xFF
    info.depth.write_bytes(bytes(raw))
    with pytest.raises(DataError, match=r"depth frame 3 is corrupt"):
        _consume(info.sidecar)


def _rewrite_depth(info, frames):
    w = DepthWriter(info.depth)
    for f in frames:
        w.write(f)
    w.close()


def test_depth_frame_count_mismatch(tmp_path):
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(_first(clips))
    _rewrite_depth(info, [np.zeros((480, 640), np.uint16)] * (info.n_frames - 1))
    with pytest.raises(DataError, match="holds 7 depth frame"):
        _consume(info.sidecar)


def test_depth_frame_size_mismatch(tmp_path):
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(_first(clips))
    _rewrite_depth(info, [np.zeros((240, 320), np.uint16)] * info.n_frames)
    with pytest.raises(DataError, match=r"depth frame 0 is uint16 \(240, 320\); expected uint16 \(480, 640\)"):
        _consume(info.sidecar)


def test_colour_frame_count_mismatch(tmp_path):
    clips = copy_of("tiny", tmp_path)
    sidecar = _first(clips)
    obj = json.loads(sidecar.read_text())
    obj["n_frames"] = 9  # the colour video and the depth archive have 8
    sidecar.write_text(json.dumps(obj))
    with pytest.raises(DataError, match="holds 8 depth frame"):
        _consume(sidecar)
    _rewrite_depth(read_sidecar(sidecar), [np.zeros((480, 640), np.uint16)] * 9)
    with pytest.raises(DataError, match=r"ended after 8 frame\(s\) but the sidecar says n_frames=9"):
        _consume(sidecar)


def test_colour_size_mismatch(tmp_path):
    clips = copy_of("tiny", tmp_path)
    sidecar = _first(clips)
    obj = json.loads(sidecar.read_text())
    obj["width"], obj["height"] = 320, 240
    sidecar.write_text(json.dumps(obj))
    with pytest.raises(DataError, match=r"frame 0 is \(480, 640, 3\); the sidecar says \(240, 320, 3\)"):
        _consume(sidecar)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda o: o.pop("gesture"), "sidecar lacks key 'gesture'"),
        (lambda o: o.update(format="other/1"), "format is 'other/1'"),
        (lambda o: o.update(color="missing.avi"), "colour file .*missing.avi does not exist"),
        (lambda o: o.update(fps=-1), "must be positive"),
        (lambda o: o.update(intrinsics={"fx": 1}), "fx, fy, cx, cy"),
        (lambda o: o.update(markers={"colors_bgr": [[1, 2, 3]]}), "21 BGR triples"),
    ],
)
def test_bad_sidecar(tmp_path, edit, message):
    clips = copy_of("tiny", tmp_path)
    sidecar = _first(clips)
    obj = json.loads(sidecar.read_text())
    edit(obj)
    sidecar.write_text(json.dumps(obj))
    with pytest.raises(DataError, match=message) as exc:
        read_sidecar(sidecar)
    assert str(sidecar) in str(exc.value)


def test_sidecar_not_json(tmp_path):
    bad = tmp_path / "x.clip.json"
    bad.write_text("{not json")
    with pytest.raises(DataError, match="not a readable JSON sidecar"):
        read_sidecar(bad)


def test_directory_without_clips(tmp_path):
    with pytest.raises(DataError, match="no '\\*.clip.json' clip sidecars"):
        extract_landmarks(tmp_path, QUIET)
    with pytest.raises(DataError, match="no such file or directory"):
        extract_landmarks(tmp_path / "nope", QUIET)


def test_cli_writes_nothing_for_a_broken_clip(tmp_path):
    clips = copy_of("tiny", tmp_path)
    info = read_sidecar(sorted(clips.glob("*.clip.json"))[-1])  # the last clip: the first one succeeds
    data = info.color.read_bytes()
    info.color.write_bytes(data[: len(data) // 3])
    out = tmp_path / "out"
    r = run_cli("extract", f"data.path={clips}", f"hydra.run.dir={out}", "video.progress=false")
    assert r.returncode == 2, r.stderr
    assert str(info.color) in r.stderr
    assert not (out / "manifest.json").exists() and not list(out.glob("landmarks.*"))


def test_cli_render_then_extract(tmp_path):
    clips, out = tmp_path / "clips", tmp_path / "out"
    small = [
        "data.synth.n_frames=6", "data.synth.splits.train_persons=1", "data.synth.splits.train_videos_per_gesture=1",
        "data.synth.splits.test_videos_per_gesture=0", "data.synth.splits.people_persons=0", "video.progress=false",
        "video.render.max_videos=1", "data.min_valid_frames=1",
    ]
    r = run_cli("render", f"hydra.run.dir={clips}", *small)
    assert r.returncode == 0, r.stderr
    manifest = json.loads((clips / "manifest.json").read_text())
    assert manifest["n_clips"] == 1 and (clips / "ground_truth.csv.gz").is_file()
    r = run_cli("extract", f"data.path={clips}", f"hydra.run.dir={out}", "video.progress=false")
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "manifest.json").read_text())["metrics"]
    assert m["video_frames"] == 6 and m["landmark_error_mm"] < 2.0
    assert (out / "landmarks.csv.gz").is_file()


def test_sidecar_gesture_outside_the_vocabulary_is_refused_before_decoding(tmp_path, monkeypatch):
    """Issue 11, defect 2: a clip labelled 'clap' used to become a fifth class."""
    import repro.video.extract as extract

    clips = copy_of("tiny", tmp_path)
    sidecar = _first(clips)
    obj = json.loads(sidecar.read_text())
    obj["gesture"] = "clap"
    sidecar.write_text(json.dumps(obj))

    def no_decoding(*a, **k):
        raise AssertionError("a clip was opened before the labels were checked")

    monkeypatch.setattr(extract, "ClipReader", no_decoding)
    with pytest.raises(DataError, match=r"unknown gesture name\(s\) \['clap'\]; the vocabulary is \['wave'") as exc:
        extract_landmarks(clips, QUIET)
    assert str(sidecar) in str(exc.value)
    # A vocabulary that has the gesture accepts the clip (the check passes, decoding starts).
    with pytest.raises(AssertionError, match="opened before"):
        extract_landmarks(clips, QUIET, gestures=("wave", "pick", "stack", "push", "clap"))
