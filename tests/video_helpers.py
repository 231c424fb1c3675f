"""Small rendered clip sets shared by the video tests (rendered once per test session)."""
from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

from repro.synth.generate import GeneratorConfig, SplitPlan, generate
from repro.video.render import render_dataset
from repro.config.video import RenderConfig

_CACHE: dict[str, Path] = {}
_ROOT = Path(tempfile.mkdtemp(prefix="repro-video-tests-"))
atexit.register(shutil.rmtree, _ROOT, True)

# name -> (generator config, render config). Kept small: the default (non-slow) video tests
# render ~600 frames in all.
SETS = {
    # A perfect sensor: landmarks are the true hand; the depth image has no noise or holes.
    "clean": (
        GeneratorConfig(n_frames=20, difficulty=0.0, splits=SplitPlan(
            train_persons=1, train_videos_per_gesture=1, test_videos_per_gesture=0, people_persons=0)),
        RenderConfig(depth_noise=0.0, depth_hole_fraction=0.0),
    ),
    # The generator's default noise, rendered with the default depth noise: just enough videos
    # for the recognition pipeline (train 12, test 4).
    "noisy": (
        GeneratorConfig(n_frames=30, splits=SplitPlan(
            train_persons=2, train_videos_per_gesture=3, test_persons=1, test_videos_per_gesture=1,
            people_persons=0)),
        RenderConfig(),
    ),
    "tiny": (
        GeneratorConfig(n_frames=8, splits=SplitPlan(
            train_persons=1, train_videos_per_gesture=1, test_videos_per_gesture=0, people_persons=0)),
        RenderConfig(max_videos=2),
    ),
}


def rendered(name: str, seed: int = 0) -> Path:
    """Directory of the rendered clip set ``name`` (read-only: copy before modifying)."""
    key = f"{name}-{seed}"
    if key not in _CACHE:
        gen, render = SETS[name]
        out = _ROOT / key
        data = generate(gen, seed=seed)
        render_dataset(data, out, cfg=render, seed=seed, depth_noise_coeff=gen.sensor.depth_noise_coeff, progress=False)
        _CACHE[key] = out
    return _CACHE[key]


def copy_of(name: str, dest: Path) -> Path:
    """A private copy of a rendered set, for tests that break files."""
    target = dest / name
    shutil.copytree(rendered(name), target)
    return target
