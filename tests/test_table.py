"""The landmark table: round trips and every validation error of the import path."""
from __future__ import annotations

import gzip

import numpy as np
import pandas as pd
import pytest

from repro.data.table import LandmarkSet, read_table, to_long, write_table
from repro.errors import DataError
from repro.synth import GeneratorConfig, SplitPlan, generate


@pytest.fixture(scope="module")
def small_set() -> LandmarkSet:
    cfg = GeneratorConfig(
        n_frames=40, splits=SplitPlan(train_persons=2, train_videos_per_gesture=2, test_persons=1,
                                       test_videos_per_gesture=1, people_persons=1,
                                       people_gestures_per_person=4)
    )
    return generate(cfg, seed=7)


@pytest.mark.parametrize("suffix", ["csv", "csv.gz", "parquet"])
def test_round_trip_is_bit_identical(small_set, tmp_path, suffix):
    path = write_table(small_set, tmp_path / f"landmarks.{suffix}")
    back = read_table(path, min_valid_frames=1)
    assert np.isnan(small_set.landmarks).any()  # dropouts are part of what must survive
    np.testing.assert_array_equal(back.landmarks, small_set.landmarks)  # NaN == NaN here
    pd.testing.assert_frame_equal(back.meta.astype(str), small_set.meta.astype(str))
    assert back.sha256() == small_set.sha256()


def test_gzip_output_is_byte_stable(small_set, tmp_path):
    a = write_table(small_set, tmp_path / "a.csv.gz").read_bytes()
    b = write_table(small_set, tmp_path / "b.csv.gz").read_bytes()
    assert a == b


def _write(df: pd.DataFrame, path):
    df.to_csv(path, index=False)
    return path


def _valid_long(small_set) -> pd.DataFrame:
    return to_long(small_set)


def test_missing_rows_are_missing_detections(small_set, tmp_path):
    long = _valid_long(small_set)
    drop = long.index[(long["video_id"] == small_set.meta["video_id"][0]) & (long["frame"] == 3)]
    back = read_table(_write(long.drop(drop), tmp_path / "t.csv"), min_valid_frames=1)
    assert np.isnan(back.landmarks[0, 3]).all()
    np.testing.assert_array_equal(back.landmarks[1:], small_set.landmarks[1:])


def test_table_without_split_gets_person_disjoint_split(small_set, tmp_path):
    long = _valid_long(small_set).drop(columns="split")
    long = long[long["video_id"].str.startswith(("train", "test"))]
    back = read_table(_write(long, tmp_path / "t.csv"), min_valid_frames=1, split_seed=1,
                      test_person_fraction=0.34)
    persons = back.meta.groupby("split")["person_id"].unique()
    assert set(persons["train"]).isdisjoint(persons["test"])
    again = read_table(tmp_path / "t.csv", min_valid_frames=1, split_seed=1, test_person_fraction=0.34)
    assert (again.meta["split"] == back.meta["split"]).all()


def _expect(path, *fragments, **kw):
    with pytest.raises(DataError) as info:
        read_table(path, **kw)
    message = str(info.value)
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, message
    return message


def test_missing_file(tmp_path):
    _expect(tmp_path / "nope.csv", "no such file")


def test_empty_file(tmp_path):
    (tmp_path / "e.csv").write_text("")
    _expect(tmp_path / "e.csv", "empty")


def test_header_only(tmp_path):
    (tmp_path / "h.csv").write_text("video_id,person_id,gesture,split,frame,landmark,x,y,z\n")
    _expect(tmp_path / "h.csv", "no rows")


def test_unknown_suffix(tmp_path):
    (tmp_path / "t.txt").write_text("a")
    _expect(tmp_path / "t.txt", ".csv")


def test_corrupt_gzip(tmp_path):
    (tmp_path / "t.csv.gz").write_bytes(b"not gzip at all")
    _expect(tmp_path / "t.csv.gz", "not a readable CSV")


def test_missing_and_extra_columns(small_set, tmp_path):
    long = _valid_long(small_set).drop(columns="z").assign(extra=1)
    _expect(_write(long, tmp_path / "t.csv"), "missing column(s) ['z']", "unexpected column(s) ['extra']")


def test_non_numeric_coordinate_names_line(small_set, tmp_path):
    long = _valid_long(small_set).astype({"x": object})
    long.loc[5, "x"] = "abc"
    _expect(_write(long, tmp_path / "t.csv"), "column 'x'", "'abc'", "line 7")


def test_infinite_coordinate(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[2, "y"] = np.inf
    _expect(_write(long, tmp_path / "t.csv"), "column 'y'", "finite")


def test_landmark_out_of_range(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[0, "landmark"] = 23
    _expect(_write(long, tmp_path / "t.csv"), "column 'landmark'", "0-20", "23")


def test_non_integer_frame(small_set, tmp_path):
    long = _valid_long(small_set).astype({"frame": float})
    long.loc[4, "frame"] = 1.5
    _expect(_write(long, tmp_path / "t.csv"), "column 'frame'", "integers")


def test_duplicate_rows(small_set, tmp_path):
    long = _valid_long(small_set)
    long = pd.concat([long, long.iloc[[10]]])
    _expect(_write(long, tmp_path / "t.csv"), "duplicate row", str(long.iloc[10]["video_id"]))


def test_unknown_gesture(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[long["gesture"] == "push", "gesture"] = "shove"
    _expect(_write(long, tmp_path / "t.csv"), "unknown gesture name(s) ['shove']", "data.gestures")


def test_custom_gesture_vocabulary_is_accepted(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[long["gesture"] == "push", "gesture"] = "shove"
    data = read_table(_write(long, tmp_path / "t.csv"), gestures=["wave", "pick", "stack", "shove"],
                      min_valid_frames=1)
    assert "shove" in set(data.meta["gesture"])


def test_unknown_split(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[long["split"] == "people", "split"] = "holdout"
    _expect(_write(long, tmp_path / "t.csv"), "unknown split name(s) ['holdout']")


def test_blank_video_id(small_set, tmp_path):
    long = _valid_long(small_set).astype({"video_id": object})
    long.loc[3, "video_id"] = ""
    _expect(_write(long, tmp_path / "t.csv"), "column 'video_id'", "non-empty")


def test_inconsistent_metadata_within_a_video(small_set, tmp_path):
    long = _valid_long(small_set)
    vid = small_set.meta["video_id"][0]
    long.loc[(long["video_id"] == vid) & (long["frame"] == 0), "gesture"] = "pick"
    _expect(_write(long, tmp_path / "t.csv"), f"video '{vid}' has several values", "column 'gesture'")


def test_too_few_valid_frames(small_set, tmp_path):
    long = _valid_long(small_set)
    vid = small_set.meta["video_id"][1]
    long.loc[(long["video_id"] == vid) & (long["frame"] >= 5), ["x", "y", "z"]] = np.nan
    _expect(_write(long, tmp_path / "t.csv"), vid, "fewer than 10 frames", min_valid_frames=10)


def test_split_lacking_a_gesture(small_set, tmp_path):
    long = _valid_long(small_set)
    long = long[~((long["split"] == "test") & (long["gesture"] == "wave"))]
    _expect(_write(long, tmp_path / "t.csv"), "split 'test' has no videos of gesture(s) ['wave']")


def test_no_training_videos(small_set, tmp_path):
    long = _valid_long(small_set)
    long = long[long["split"] != "train"]
    _expect(_write(long, tmp_path / "t.csv"), "no videos in split 'train'")


def test_single_person_without_split(small_set, tmp_path):
    long = _valid_long(small_set).drop(columns="split").assign(person_id="P1")
    _expect(_write(long, tmp_path / "t.csv"), "only one person")


def test_truncated_gzip(small_set, tmp_path):
    path = write_table(small_set, tmp_path / "t.csv.gz")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _expect(path, "not a readable CSV")


def test_person_overlap_is_a_warning_not_an_error(small_set, tmp_path):
    from repro.data.validate import validate

    meta = small_set.meta.copy()
    meta.loc[meta["split"] == "test", "person_id"] = meta.loc[meta["split"] == "train", "person_id"].iloc[0]
    data = LandmarkSet(small_set.landmarks, meta)
    warnings = validate(data, gestures=["wave", "pick", "stack", "push"], min_valid_frames=1)
    assert any("both 'train' and 'test'" in w for w in warnings)


def test_written_table_is_a_valid_gzip_csv(small_set, tmp_path):
    path = write_table(small_set, tmp_path / "t.csv.gz")
    with gzip.open(path, "rt") as fh:
        assert fh.readline().strip() == "video_id,person_id,gesture,split,frame,landmark,x,y,z"


# --------------------------------------------------------------------------- bounds from the data


def test_frame_beyond_the_cap_is_refused_before_allocation(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[7, "frame"] = 10**9  # would be (n_videos, 10**9, 21, 3) float64: petabytes
    _expect(_write(long, tmp_path / "t.csv"), "column 'frame'", "0-99999", "1000000000", "line 9",
            "max_frames=100000")


def test_max_frames_is_the_callers_cap(small_set, tmp_path):
    path = _write(_valid_long(small_set), tmp_path / "t.csv")
    _expect(path, "column 'frame'", "0-29", max_frames=30)  # the clips have 40 frames
    assert read_table(path, min_valid_frames=1, max_frames=40).n_frames == 40


def test_sparse_frame_index_names_the_line(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[3, "frame"] = 400  # the table has 40 (now 41) distinct frames: 400 is > 8 x beyond them
    _expect(_write(long, tmp_path / "t.csv"), "too sparse", "largest is 400", "line 5", "41 distinct")
    # 16 videos x 40 frames filled, plus one: up to 8 x 641 slots, i.e. 320 frames per video.
    long.loc[3, "frame"] = 320
    _expect(_write(long, tmp_path / "t.csv"), "too sparse", "16 video(s) x 321 frames")
    long.loc[3, "frame"] = 319  # just within: accepted, the array grows to 320 frames
    assert read_table(_write(long, tmp_path / "t.csv"), min_valid_frames=1).n_frames == 320


def test_many_short_videos_beside_one_long_one_are_refused(small_set, tmp_path):
    """Each frame index is dense, but the (video, frame) array would be mostly padding:
    500 one-row videos next to a 40-frame one would need 500 x 40 slots for 540 rows."""
    long = _valid_long(small_set)
    stub = long.iloc[[0] * 500].assign(video_id=[f"stub{i}" for i in range(500)])
    _expect(_write(pd.concat([long, stub]), tmp_path / "t.csv"), "too sparse", "slots", "video 'stub0'")


def test_sparseness_ratio_is_a_parameter(small_set, tmp_path):
    long = _valid_long(small_set)
    long.loc[3, "frame"] = 100
    path = _write(long, tmp_path / "t.csv")
    _expect(path, "too sparse", max_frame_ratio=2.0)
    assert read_table(path, min_valid_frames=1, max_frame_ratio=4.0).n_frames == 101
    with pytest.raises(Exception, match="max_frame_ratio must be >= 1"):
        read_table(path, max_frame_ratio=0.5)


@pytest.mark.parametrize("value, column", [(1e200, "x"), (-1e7, "y"), (2e6, "z")])
def test_huge_coordinate_names_file_and_column(small_set, tmp_path, value, column):
    long = _valid_long(small_set)
    long.loc[6, column] = value
    path = _write(long, tmp_path / "t.csv")
    _expect(path, str(path), f"column '{column}'", "within +-1e+06", "line 8")


def test_coordinates_in_millimetres_are_accepted(small_set, tmp_path):
    long = _valid_long(small_set)
    long[["x", "y", "z"]] *= 1000.0
    data = read_table(_write(long, tmp_path / "t.csv"), min_valid_frames=1)
    assert np.nanmax(np.abs(data.landmarks)) > 100


def test_ids_spelled_like_missing_values_are_names(small_set, tmp_path):
    long = _valid_long(small_set)
    vid = small_set.meta["video_id"][0]
    long["video_id"] = long["video_id"].replace({vid: "NA"})
    long["person_id"] = long["person_id"].replace({"P0000": "null", "P0001": "N/A"})
    data = read_table(_write(long, tmp_path / "t.csv"), min_valid_frames=1)
    assert "NA" in set(data.meta["video_id"])
    assert {"null", "N/A"} <= set(data.meta["person_id"])
    # ...while a coordinate spelled so is still a missing detection.
    long = long.astype({"x": object})
    long.loc[0, "x"] = "NA"
    back = read_table(_write(long, tmp_path / "t.csv"), min_valid_frames=1)
    assert np.isnan(back.landmarks[0, 0, 0, 0])


def test_in_memory_set_with_a_gesture_outside_the_vocabulary(small_set):
    from repro.data.validate import validate

    meta = small_set.meta.copy()
    meta.loc[0, "gesture"] = "clap"
    data = LandmarkSet(small_set.landmarks, meta, source="clips/")
    with pytest.raises(DataError, match=r"clips/: column 'gesture': unknown gesture name\(s\) \['clap'\]"):
        validate(data, gestures=("wave", "pick", "stack", "push"), min_valid_frames=1)
