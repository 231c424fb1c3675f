"""The seams of a run (:mod:`repro.run.extensions`): the core loads its own sources and refuses a
source or optional stage that the caller did not hand in, before any work; the shell's
extensions declare the sections they read."""
from __future__ import annotations

from dataclasses import replace

import pytest

from conftest import SMALL, compose
from repro.app.extensions import EXTENSIONS
from repro.data.load import CORE_SOURCES, LoadedData, load_landmarks, source_of
from repro.data.schema import DATA_SOURCES
from repro.errors import ConfigError
from repro.run.extensions import Extensions, Source
from repro.run.pipeline import run_pipeline


def test_every_data_source_is_provided_by_the_core_or_the_shell():
    assert set(CORE_SOURCES) | set(EXTENSIONS.sources) == set(DATA_SOURCES)
    assert not set(CORE_SOURCES) & set(EXTENSIONS.sources)


@pytest.mark.parametrize("override, what", [("robot.enabled=true", "robot stage"),
                                            ("video.detection_probe=clip.avi", "detection_probe stage")])
def test_the_core_refuses_an_optional_stage_nobody_provided_before_any_work(override, what, tmp_path):
    cfg = compose("run", SMALL + [override])
    with pytest.raises(ConfigError, match=what):
        run_pipeline(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_the_core_refuses_a_source_nobody_provided(tmp_path):
    cfg = compose("run", SMALL + ["data=video", f"data.path={tmp_path}"])
    with pytest.raises(ConfigError, match="data.source=video"):
        load_landmarks(cfg.data, seed=0)
    with pytest.raises(ConfigError, match="data.source=video"):
        run_pipeline(cfg, tmp_path / "run")


def test_a_caller_adds_a_source_with_the_sections_it_reads():
    synthetic = compose("run", SMALL)
    seen = {}

    def load(cfg, seed, sections):
        seen.update(sections)
        return CORE_SOURCES["synthetic"].load(cfg, seed, sections)

    mine = Extensions(sources={"video": Source(load, sections=("video",))})
    cfg = replace(synthetic.data, source=type(synthetic.data.source)("video"))
    assert source_of("video", mine).sections == ("video",)
    loaded = load_landmarks(cfg, seed=0, sections={"video": synthetic.video, "robot": synthetic.robot},
                            extensions=mine)
    assert isinstance(loaded, LoadedData) and loaded.data.n_videos > 0
    assert set(seen) == {"video"}  # only the sections the source declared
