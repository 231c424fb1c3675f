"""Shared fixtures: real configs composed from conf/ (as `repro` composes them) and small runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"

# Small but complete data: every split and gesture present, a few seconds per run.
SMALL = [
    "data.synth.n_frames=60",
    "data.synth.splits.train_persons=3",
    "data.synth.splits.train_videos_per_gesture=6",
    "data.synth.splits.test_videos_per_gesture=2",
    "data.synth.splits.people_persons=6",
    "data.synth.splits.people_gestures_per_person=2",
    "data.min_valid_frames=20",
    "metrics.timing_repeats=1",
]


def compose(config_name: str = "run", overrides: list[str] | None = None, *, as_object: bool = True):
    """Compose a real config from conf/ with Hydra, as the CLI does."""
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = hydra_compose(config_name=config_name, overrides=list(overrides or []))
    return OmegaConf.to_object(cfg) if as_object else cfg


@pytest.fixture
def small_run_config():
    """A composed RunConfig on small synthetic data (extra overrides appended)."""

    def make(*extra: str):
        return compose("run", SMALL + list(extra))

    return make


def run_cli(*args: str, cwd: Path | None = None, env: dict | None = None, timeout: float = 600):
    """Run the installed `repro` command in a subprocess; returns CompletedProcess."""
    exe = Path(sys.executable).with_name("repro")
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run(
        [str(exe), *args], cwd=cwd or ROOT, env=full_env, capture_output=True, text=True, timeout=timeout
    )
