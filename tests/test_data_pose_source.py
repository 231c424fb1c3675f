"""`data=pose`: the .pose import wired as a data source (config option, loader, split, errors)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import compose, require_real_hands, run_cli
from repro.config import DataSource
from repro.data.load import load_landmarks
from repro.data.schema import DATA_SOURCES
from repro.errors import ConfigError, DataError

pytest.importorskip("pose_format")
from test_pose import write_pose  # noqa: E402  (the tiny Holistic-like .pose writer)

LANGUAGES = ("ase", "gsg", "bzs", "lls")
LETTERS = ("A", "B")


def _letter_clip(letter: str, seed: int, frames: int = 12) -> np.ndarray:
    """A hand whose landmarks move a lot for ``A`` and little for ``B`` (distinct variances)."""
    rng = np.random.default_rng(seed)
    base = rng.normal(0.0, 1.0, (1, 21, 3))
    scale = 1.0 if letter == "A" else 0.05
    return (base + rng.normal(0.0, scale, (frames, 21, 3))).astype(np.float32).astype(np.float64)


@pytest.fixture
def lexicon(tmp_path):
    return make_lexicon(tmp_path / "lexicon")


def make_lexicon(root):
    """4 languages x 2 letters x 3 clips with index.csv, plus one clip without the right hand."""
    index = ["path,spoken_language,signed_language,start,end,words,glosses,priority"]
    for li, lang in enumerate(LANGUAGES):
        (root / lang).mkdir(parents=True)
        for letter in LETTERS:
            for k in range(3):
                write_pose(root / lang / f"{letter}{k}.pose", right=_letter_clip(letter, 100 * li + 10 * ord(letter) + k))
                index.append(f"{lang}/{letter}{k}.pose,xx,{lang},0,1,{letter},{letter},0")
    write_pose(root / "ase" / "left_only.pose", left=_letter_clip("A", 7))
    index.append("ase/left_only.pose,xx,ase,0,1,A,A,0")
    (root / "index.csv").write_text("\n".join(index) + "\n")
    return root


def test_pose_is_a_data_source_built_from_the_one_list():
    assert [s.value for s in DataSource] == list(DATA_SOURCES)
    assert DataSource.pose.value == "pose"


def _pose_cfg(path, *extra):
    return compose("run", ["data=pose", f"data.path={path}", "data.gestures=[A,B]", "data.min_valid_frames=6", *extra])


def test_loader_reads_pose_with_a_language_disjoint_split(lexicon):
    cfg = _pose_cfg(lexicon)
    loaded = load_landmarks(cfg.data, seed=0)
    meta = loaded.data.meta
    assert len(meta) == len(LANGUAGES) * len(LETTERS) * 3  # the left-only clip skipped
    assert set(meta["split"]) == {"train", "test"}
    train_langs = set(meta.loc[meta.split == "train", "person_id"])
    test_langs = set(meta.loc[meta.split == "test", "person_id"])
    assert train_langs and test_langs and not train_langs & test_langs
    assert (meta["person_id"] == meta["language"]).all()
    # the split is seeded: same seed, same split; the data themselves do not depend on it
    again = load_landmarks(cfg.data, seed=0).data
    assert again.sha256() == loaded.data.sha256()
    only = load_landmarks(_pose_cfg(lexicon, "data.languages=[ase,gsg]").data, seed=0).data
    assert set(only.meta["language"]) == {"ase", "gsg"}


def test_missing_hand_fails_when_not_skipped(lexicon):
    cfg = _pose_cfg(lexicon, "data.skip_missing_hand=false")
    with pytest.raises(DataError, match=r"left_only.pose.*right hand is complete in 0"):
        load_landmarks(cfg.data, seed=0)


def test_pose_needs_a_path():
    cfg = compose("run", ["data=pose", "data.path=null"])
    with pytest.raises(ConfigError, match="data=pose needs data.path"):
        load_landmarks(cfg.data, seed=0)


def test_unknown_letter_in_vocabulary_check_is_one_line(lexicon):
    # a vocabulary letter with no clip leaves a split without it: the table import's rule
    cfg = _pose_cfg(lexicon, "data.gestures=[A,B,Z]")
    with pytest.raises(DataError) as err:
        load_landmarks(cfg.data, seed=0)
    assert "'Z'" in str(err.value) or "Z" in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.slow
def test_repro_run_data_pose_end_to_end(lexicon, tmp_path):
    out = tmp_path / "run"
    proc = run_cli(
        "run", "data=pose", f"data.path={lexicon}", "data.gestures=[A,B]", "data.min_valid_frames=6",
        "tracking=none", "baseline=none", "metrics.timing_repeats=1", f"hydra.run.dir={out}",
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    assert results["metrics"]["accuracy_train"] == pytest.approx(1.0)


def test_repro_run_bad_pose_path_exits_2(tmp_path):
    proc = run_cli("run", "data=pose", f"data.path={tmp_path / 'nope'}", "tracking=none", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 2
    assert "nope" in proc.stderr and "no such file or directory" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "r" / "results.json").exists()


@pytest.mark.slow
def test_real_fingerspelling_leave_one_language_out(tmp_path):
    """The exploratory real-motion run at a small budget (no baselines, notes or tracking)."""
    import pandas as pd

    require_real_hands()
    out = tmp_path / "fs"
    proc = run_cli("run", "experiment=real_fingerspelling", "tracking=none", "baseline=none",
                   "notes.enabled=false", "metrics.timing_repeats=1", f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr[-2000:]
    results = json.loads((out / "results.json").read_text())
    folds = pd.read_csv(out / "lopo.csv")
    assert results["config"]["experiment"] == "real_fingerspelling"
    assert len(folds) == results["metrics"]["lopo_n_folds"] == 15  # one fold per sign language
    assert set(folds["n_videos"]) == {4} and folds["person_id"].is_unique  # A, B, J, Z once each
    m = results["metrics"]
    assert m["lopo_accuracy"] == pytest.approx(folds["correct"].sum() / 60)
    assert m["lopo_accuracy_ci_low"] < m["lopo_accuracy"] < m["lopo_accuracy_ci_high"]
