"""The .pose reader: tiny files written with pose-format in the test, and the real lexicon (slow)."""
from __future__ import annotations

import numpy as np
import pytest

from repro.data.lexicon import LEXICON_SUBDIR, WHEELS
from repro.data.pose import POSE_META_COLUMNS, read_pose, write_pose_table
from repro.data.schema import LANDMARK_NAMES
from repro.data.table import read_table
from repro.errors import DataError

pose_format = pytest.importorskip("pose_format")
from pose_format import Pose  # noqa: E402
from pose_format.numpy import NumPyPoseBody  # noqa: E402
from pose_format.pose_header import PoseHeader, PoseHeaderComponent, PoseHeaderDimensions  # noqa: E402


def _component(name: str, n: int) -> PoseHeaderComponent:
    return PoseHeaderComponent(name, [f"P{i}" for i in range(n)], [], [(255, 0, 0)], "XYZC")


def write_pose(path, *, right=None, left=None, fps=25.0, components=("POSE_LANDMARKS", "LEFT_HAND_LANDMARKS", "RIGHT_HAND_LANDMARKS")):
    """A Holistic-like .pose file; ``right``/``left``: (frames, 21, 3) arrays, NaN = not detected."""
    frames = next(a for a in (right, left) if a is not None).shape[0]
    sizes = {"POSE_LANDMARKS": 3, "LEFT_HAND_LANDMARKS": 21, "RIGHT_HAND_LANDMARKS": 21}
    parts, confs = [], []
    for name in components:
        block = {"RIGHT_HAND_LANDMARKS": right, "LEFT_HAND_LANDMARKS": left}.get(name)
        if block is None:
            block = np.full((frames, sizes[name], 3), np.nan)
        parts.append(np.nan_to_num(block, nan=0.0))
        confs.append(np.isfinite(block).all(axis=-1).astype(np.float32))
    data = np.concatenate(parts, axis=1)[:, None].astype(np.float32)
    conf = np.concatenate(confs, axis=1)[:, None]
    header = PoseHeader(0.2, PoseHeaderDimensions(1, 1, 1), [_component(n, sizes[n]) for n in components])
    body = NumPyPoseBody(fps, np.ma.masked_array(data, mask=np.repeat(conf[..., None] == 0, 3, axis=-1)), conf)
    with open(path, "wb") as fh:
        Pose(header, body).write(fh)
    return path


def _hand(frames: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 1.0, (frames, 21, 3)).astype(np.float32).astype(np.float64)


def test_reads_the_chosen_hand_with_dropouts_as_nan(tmp_path):
    right, left = _hand(6, 0), _hand(6, 1)
    right[2] = np.nan  # the hand was not found in frame 2
    right[4, 7] = np.nan  # one landmark missing in frame 4
    file = write_pose(tmp_path / "clip.pose", right=right, left=left)
    data = read_pose(file)
    assert data.landmarks.shape == (1, 6, len(LANDMARK_NAMES), 3)
    np.testing.assert_array_equal(np.isnan(data.landmarks[0]), np.isnan(right))
    np.testing.assert_allclose(data.landmarks[0][np.isfinite(right)], right[np.isfinite(right)], rtol=1e-6)
    other = read_pose(file, hand="left")
    np.testing.assert_allclose(other.landmarks[0], left, rtol=1e-6)
    assert list(data.meta.columns) == list(POSE_META_COLUMNS)
    assert data.meta.loc[0, "n_frames"] == 6 and data.meta.loc[0, "fps"] == 25.0


def test_directory_labels_from_index_and_padding(tmp_path):
    for lang, frames in (("ase", 5), ("gsg", 8)):
        (tmp_path / lang).mkdir()
        write_pose(tmp_path / lang / "a.pose", right=_hand(frames))
        write_pose(tmp_path / lang / "b.pose", right=_hand(frames, 3))
    (tmp_path / "index.csv").write_text(
        "path,spoken_language,signed_language,start,end,words,glosses,priority\n"
        "ase/a.pose,en,ase,0,1,A,A,0\nase/b.pose,en,ase,0,1,B,B,0\n"
        "ase/a.pose,fr,fsl,0,1,A,A,0\n"  # create_index.py's copy under another code: ignored
        "gsg/a.pose,de,gsg,0,1,A,A,0\ngsg/b.pose,de,gsg,0,1,B,B,0\n"
    )
    data = read_pose(tmp_path)
    assert data.landmarks.shape[:2] == (4, 8)
    assert list(data.meta["language"]) == ["ase", "ase", "gsg", "gsg"]
    assert list(data.meta["letter"]) == ["A", "B", "A", "B"]
    assert list(data.meta["person_id"]) == list(data.meta["language"])
    assert list(data.meta["n_frames"]) == [5, 5, 8, 8]
    assert np.isnan(data.landmarks[0, 5:]).all() and np.isfinite(data.landmarks[2]).all()
    only = read_pose(tmp_path, languages=["gsg"], letters=["B"])
    assert list(only.meta["video_id"]) == ["gsg/b"]


def test_table_written_from_pose_reads_back(tmp_path):
    for lang in ("ase", "gsg", "bzs", "lls"):
        (tmp_path / lang).mkdir()
        for letter in "AB":
            write_pose(tmp_path / lang / f"{letter}.pose", right=_hand(4, ord(letter)))
    out = tmp_path / "real.csv.gz"
    data = write_pose_table(tmp_path, out)
    table = read_table(out, gestures=["A", "B"], min_valid_frames=2)
    assert set(table.meta["split"]) == {"train", "test"}  # the import's language-disjoint split
    for split in ("train", "test"):
        assert set(table.meta.loc[table.meta.split == split, "gesture"]) == {"A", "B"}
    order = [list(data.meta["video_id"]).index(v) for v in table.meta["video_id"]]
    np.testing.assert_array_equal(table.landmarks, data.landmarks[order])


@pytest.mark.parametrize(
    "make, kwargs, message",
    [
        (lambda p: p / "nope.pose", {}, "no such file"),
        (lambda p: ((p / "empty").mkdir(), p / "empty")[1], {}, "no .pose files"),
        (lambda p: ((p / "x.txt").write_text("x"), p / "x.txt")[1], {}, "expected a .pose file"),
        (lambda p: ((p / "bad.pose").write_bytes(b"\x00\x01garbage"), p / "bad.pose")[1], {}, "not a readable .pose file"),
        (lambda p: write_pose(p / "c.pose", right=_hand(3)), {"hand": "middle"}, "unknown hand 'middle'"),
        (lambda p: write_pose(p / "c.pose", left=_hand(3)), {}, "right hand is complete in 0 of 3 frames"),
        (lambda p: write_pose(p / "c.pose", right=_hand(3), components=("POSE_LANDMARKS", "RIGHT_HAND_LANDMARKS")),
         {"hand": "left"}, "no component LEFT_HAND_LANDMARKS"),
        (lambda p: write_pose(p / "c.pose", right=_hand(3)), {"letters": ["Z"]}, "no clip left"),
    ],
)
def test_bad_input_is_one_line_data_error(tmp_path, make, kwargs, message):
    path = make(tmp_path)
    with pytest.raises(DataError) as err:
        read_pose(path, **kwargs)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_truncated_file_names_the_file(tmp_path):
    good = write_pose(tmp_path / "c.pose", right=_hand(5))
    raw = good.read_bytes()
    cut = tmp_path / "cut.pose"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(DataError, match="cut.pose"):
        read_pose(cut)


def test_skip_missing_hand_drops_and_says_so(tmp_path):
    write_pose(tmp_path / "a.pose", right=_hand(3))
    write_pose(tmp_path / "b.pose", left=_hand(3))
    data = read_pose(tmp_path, skip_missing_hand=True)
    assert list(data.meta["video_id"]) == ["a"] and "1 clip(s) without the right hand skipped" in data.source


@pytest.mark.slow
def test_real_lexicon_imports_at_least_500_sequences(real_hands):
    data = real_hands
    assert data.n_videos >= 500
    assert data.meta["language"].nunique() >= 18
    seen = np.isfinite(data.landmarks).all(axis=(2, 3)).sum()
    assert seen >= 0.9 * data.meta["n_frames"].sum()  # the right hand is there in >= 90 % of frames
    assert WHEELS[0].members[0].rstrip("/") == LEXICON_SUBDIR
