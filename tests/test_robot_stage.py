"""The default reproduction's robot stage: clip selection, its cache content, execute_recognised,
filmstrips and the command latency (real simulation and rendering, small budgets)."""
from __future__ import annotations

import io
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from repro.config import PerceptionConfig, RobotConfig
from repro.errors import ConfigError, DataError


def _predictions() -> pd.DataFrame:
    rows = []
    for g in ("wave", "pick", "stack", "push"):
        for i in range(3):
            rows.append({"video_id": f"test-{g}-{i}", "split": "test", "gesture": g, "predicted": g})
        rows.append({"video_id": f"train-{g}", "split": "train", "gesture": g, "predicted": g})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------- selection and cache content (pure)


def test_select_clips_is_seeded_per_gesture_and_ignores_row_order():
    from repro.robot.recognised import select_clips

    preds = _predictions()
    chosen = select_clips(preds, seed=0, per_task=2)
    assert list(chosen["gesture"]) == ["wave", "wave", "pick", "pick", "stack", "stack", "push", "push"]
    assert set(chosen["split"]) == {"test"}
    shuffled = preds.sample(frac=1.0, random_state=3)
    pd.testing.assert_frame_equal(select_clips(shuffled, seed=0, per_task=2), chosen)
    # another seed chooses other clips for some gesture (3 clips, 2 chosen: 3 subsets each)
    picks = {tuple(select_clips(preds, seed=s, per_task=2)["video_id"]) for s in range(6)}
    assert len(picks) > 1
    assert len(select_clips(preds, seed=0, per_task=10)) == 12  # all test clips, no train clip
    with pytest.raises(ConfigError, match="per_task"):
        select_clips(preds, seed=0, per_task=0)
    with pytest.raises(DataError, match="no videos in split"):
        select_clips(preds, seed=0, per_task=1, splits=("people",))


def test_recognised_cache_config_is_the_content_that_decides_the_result():
    from repro.store.cache import digest
    from repro.robot.recognised import recognised_cache_config

    preds = _predictions()
    cfg = RobotConfig()

    def key(p=preds, c=cfg, **kw):
        return digest(recognised_cache_config(p, c, seed=0, **kw))

    base = key()
    assert key(p=preds.sample(frac=1.0, random_state=1)) == base  # row order does not matter
    assert key(c=replace(cfg, frames=True, frame_width=64, episodes=3, enabled=True)) == base  # display only
    chosen = recognised_cache_config(preds, cfg, seed=0)["clips"]
    changed = preds.copy()
    changed.loc[changed["video_id"] == chosen[0][0], "predicted"] = "pick"  # a selected clip's prediction
    assert key(p=changed) != base
    unchosen = next(v for v in preds["video_id"] if v.startswith("test") and v not in {c[0] for c in chosen})
    other = preds.copy()
    other.loc[other["video_id"] == unchosen, "predicted"] = "pick"  # a clip that is not run
    assert key(p=other) == base
    assert key(c=replace(cfg, perception=PerceptionConfig(position_sd=0.01))) != base
    assert key(c=replace(cfg, per_task=3)) != base and key(per_task=3) == key(c=replace(cfg, per_task=3))
    assert digest(recognised_cache_config(preds, cfg, seed=1)) != base
    versions = recognised_cache_config(preds, cfg, seed=0)["versions"]
    assert versions["robosuite"] == "1.5.1" and "mujoco" in versions


# --------------------------------------------------------------------- execute_recognised (simulation)


def test_execute_recognised_counts_confusion_and_records():
    import json

    from repro.robot.recognised import execute_recognised

    # One clip per gesture: wave right, pick recognised as wave, stack without a decision, no push clip.
    preds = pd.DataFrame({
        "video_id": ["t-wave", "t-pick", "t-stack", "tr-push"],
        "split": ["test", "test", "test", "train"],
        "gesture": ["wave", "pick", "stack", "push"],
        "predicted": ["wave", "wave", None, "push"],
    })
    cfg = RobotConfig(perception=PerceptionConfig(position_sd=0.005))
    out = execute_recognised(preds, cfg, seed=0, per_task=1)
    json.dumps(out)  # JSON-ready
    t = out["tasks"]
    assert (t["wave"]["clips"], t["wave"]["successes"], t["wave"]["executed_successes"]) == (1, 1, 1)
    assert (t["pick"]["clips"], t["pick"]["successes"], t["pick"]["executed_successes"]) == (1, 0, 1)
    assert (t["stack"]["clips"], t["stack"]["successes"], t["stack"]["seconds_per_episode"]) == (1, 0, None)
    assert t["push"]["clips"] == 0 and t["push"]["success_rate"] is None  # its only clip is a training clip
    assert t["wave"]["seconds_per_episode"] > 0 and t["wave"]["steps_per_episode"] > 0
    conf = out["confusion"]
    assert conf["columns"] == ["wave", "pick", "stack", "push", "none"]
    assert conf["counts"] == [[1, 0, 0, 0, 0], [1, 0, 0, 0, 0], [0, 0, 0, 0, 1], [0, 0, 0, 0, 0]]
    m = out["metrics"]
    assert m["task_success_rate"] == pytest.approx(1 / 3) and m["task_wave_success_rate"] == 1.0
    assert m["task_pick_success_rate"] == 0.0 and "task_push_success_rate" not in m
    assert out["budget"]["episodes"] == 2 and out["budget"]["per_task"] == 1
    rows = {v["video_id"]: v for v in out["videos"]}
    assert set(rows) == {"t-wave", "t-pick", "t-stack"}
    assert rows["t-pick"]["perception_position_sd_m"] == 0.005 and rows["t-stack"]["pose_error_m"] is None
    assert rows["t-wave"]["pose_error_m"] == 0.0  # wave has no object to estimate
    # Deterministic apart from wall-clock fields.
    again = execute_recognised(preds, cfg, seed=0, per_task=1)

    def strip(result):
        return [{k: v for k, v in r.items() if k != "seconds"} for r in result["videos"]]

    assert strip(again) == strip(out) and again["confusion"] == conf


# --------------------------------------------------------------------- filmstrips (offscreen EGL)


def test_filmstrip_decodes_is_not_blank_and_is_the_measured_episode():
    from PIL import Image

    from repro.robot.frames import filmstrips
    from repro.robot.tasks import TaskEnvs

    cfg = RobotConfig(tasks=["wave"])
    out = filmstrips(cfg, seed=0, n_frames=4, width=64, height=48)
    assert out["available"] and out["reason"] is None
    strip = out["strips"]["wave"]
    image = Image.open(io.BytesIO(strip["image"]))
    assert image.format == "JPEG" and image.size == (4 * 64, 48) == (strip["width"], strip["height"])
    assert strip["bytes"] == len(strip["image"]) and strip["mime"] == "image/jpeg"
    assert strip["camera"] == "sideview"
    pixels = np.asarray(image.convert("RGB"), dtype=float)
    panels = [pixels[:, i * 64:(i + 1) * 64] for i in range(4)]
    assert all(p.std() > 10 for p in panels), "every frame is a picture, not a blank"
    assert np.abs(panels[0] - panels[-1]).mean() > 1, "the arm moved between the first and last frame"
    with TaskEnvs(cfg) as envs:
        measured = envs.run("wave", seed=0)
    assert strip["steps"] == measured.steps and strip["success"] == measured.success
    assert strip["frame_steps"][0] == 0 and strip["frame_steps"][-1] == measured.steps
    assert strip["frame_steps"] == sorted(strip["frame_steps"])
    png = filmstrips(cfg, seed=0, n_frames=2, width=32, height=24, fmt="png")["strips"]["wave"]
    assert Image.open(io.BytesIO(png["image"])).format == "PNG"


def test_filmstrips_without_a_renderer_give_a_reason(monkeypatch):
    import repro.robot.frames as frames

    def no_gl(*args, **kwargs):
        raise RuntimeError("Cannot initialize a EGL device display.\nmore detail")

    monkeypatch.setattr(frames, "make_env", no_gl)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    out = frames.filmstrips(RobotConfig(), seed=0)
    assert out == {"available": False, "renderer": "egl", "strips": {}, "reason": out["reason"]}
    assert "MUJOCO_GL=egl" in out["reason"] and "Cannot initialize a EGL device display" in out["reason"]
    assert "\n" not in out["reason"]


@pytest.mark.parametrize(
    "kwargs, match",
    [({"fmt": "gif"}, "format"), ({"n_frames": 1}, "n_frames"), ({"width": 8}, "frame size"),
     ({"tasks": ["fly"]}, "tasks"), ({"camera": "moonview", "tasks": ["wave"]}, "moonview")],
)
def test_bad_filmstrip_arguments_are_config_errors(kwargs, match):
    from repro.robot.frames import filmstrips

    with pytest.raises(ConfigError, match=match):
        filmstrips(RobotConfig(), seed=0, **kwargs)


# --------------------------------------------------------------------- latency


def test_command_latency_times_recognition_and_dispatch(small_run_config):
    from repro.run.experiment import fit_experiment
    from repro.robot.latency import command_latency

    exp = fit_experiment(small_run_config())
    test = np.flatnonzero(exp.mask("test"))[:2]
    clips = exp.loaded.data.landmarks[test]
    out = command_latency(clips, classifier=exp.classifier, normaliser=exp.normaliser, extractor=exp.extractor,
                          robot_cfg=RobotConfig(), seed=0, repeats=2)
    assert out["predicted"] == [str(g) for g in exp.predicted[test]]  # the same decision as the batch path
    assert out["clips"] == 2 and out["repeats"] == 2
    for name in ("recognition_seconds", "dispatch_seconds", "first_step_seconds", "total_seconds"):
        assert len(out[name]["per_clip"]) == 2 and all(v > 0 for v in out[name]["per_clip"])
    total = np.add(out["recognition_seconds"]["per_clip"], out["dispatch_seconds"]["per_clip"])
    np.testing.assert_allclose(out["total_seconds"]["per_clip"], total)
    # A waiting robot: dispatch is far below an episode (which takes tenths of a second or more).
    assert out["dispatch_seconds"]["max"] < 0.1


def test_command_latency_rejects_bad_input():
    from repro.robot.latency import command_latency

    class Fixed:
        def transform(self, x):
            return x

        def predict(self, x):
            return np.array(["jump"])

    parts = dict(classifier=Fixed(), normaliser=Fixed(), extractor=Fixed(), robot_cfg=RobotConfig())
    with pytest.raises(DataError, match="shape"):
        command_latency(np.zeros((2, 5, 3)), **parts)
    with pytest.raises(DataError, match="'jump' has no task"):
        command_latency(np.zeros((1, 5, 21, 3)), **parts)


# --------------------------------------------------------------------- the stage in `repro run` (cached)

TINY_ROBOT_RUN = [
    "data.synth.n_frames=60", "data.synth.splits.train_persons=3", "data.synth.splits.train_videos_per_gesture=6",
    "data.synth.splits.test_persons=1", "data.synth.splits.test_videos_per_gesture=1",
    "data.synth.splits.people_persons=1", "data.synth.splits.people_gestures_per_person=4",
    "data.min_valid_frames=20", "metrics.timing_repeats=1", "notes.enabled=false",
    "robot.enabled=true", "robot.per_task=1", "robot.tasks=[wave]", "robot.perception.position_sd=0.005",
]
"""4 test clips (one per gesture) -> 4 episodes; filmstrip of wave only (robot.tasks)."""


def _no_simulation(monkeypatch):
    """Make every simulating or rendering entry point of the stage fail loudly."""
    import repro.robot.frames as frames
    import repro.robot.latency as latency
    import repro.robot.recognised as recognised

    def boom(*args, **kwargs):
        raise AssertionError("the robot stage simulated on a cache hit")

    monkeypatch.setattr(recognised, "execute_recognised", boom)
    monkeypatch.setattr(latency, "command_latency", boom)
    monkeypatch.setattr(frames, "filmstrips", boom)


def test_robot_stage_in_the_pipeline_is_cached_and_feeds_the_claim_and_the_report(tmp_path, monkeypatch):
    import base64
    import json
    import re

    from PIL import Image
    from conftest import compose

    from repro.store.cache import StageCache
    from repro.run.pipeline import run_pipeline
    from repro.app.extensions import EXTENSIONS
    from repro.app.report.build import build_report

    cfg = compose("run", TINY_ROBOT_RUN)
    cache = StageCache(tmp_path / "cache")
    first = run_pipeline(cfg, tmp_path / "run1", cache=cache, extensions=EXTENSIONS)
    robot = first["robot"]
    assert first["cache"]["robot"]["hit"] is False and first["cache"]["robot_filmstrips"]["hit"] is False
    assert robot["budget"]["episodes"] == 4 and set(robot["tasks"]) == {"wave", "pick", "stack", "push"}
    assert {v["split"] for v in robot["videos"]} == {"test"}
    assert all(v["perception_position_sd_m"] == 0.005 for v in robot["videos"])
    assert robot["latency"]["measured_in_this_run"] is True and robot["latency"]["clips"] == 4
    assert robot["latency"]["total_seconds"]["median"] > 0
    assert robot["filmstrips"]["available"] and list(robot["filmstrips"]["strips"]) == ["wave"]
    # the claim reads the stage's metric: intended task achieved / clips
    m = first["metrics"]
    assert m["task_success_rate"] == sum(v["success"] for v in robot["videos"]) / 4
    [claim] = [c for c in first["claims"] if c["id"] == "robot_executes_tasks"]
    # checked on the stage's metric; a simulated arm with scripted skills is not the paper's robot
    assert claim["check"] in ("holds", "fails") and claim["class"] == "not comparable", claim
    assert claim["reproduced"] == m["task_success_rate"] and "arm simulated" in claim["reason"]
    on_disk = json.loads((tmp_path / "run1" / "results.json").read_text())
    assert on_disk["robot"]["confusion"] == robot["confusion"]

    # A rerun: cache hits, and nothing simulates or renders (the entry points would raise).
    _no_simulation(monkeypatch)
    second = run_pipeline(cfg, tmp_path / "run2", cache=cache, extensions=EXTENSIONS)
    assert second["cache"]["robot"]["hit"] is True and second["cache"]["robot_filmstrips"]["hit"] is True
    assert second["robot"]["latency"]["measured_in_this_run"] is False
    assert second["robot"]["videos"] == robot["videos"] and second["metrics"]["task_success_rate"] == m["task_success_rate"]
    assert second["robot"]["filmstrips"] == robot["filmstrips"]

    # The report: section present, the filmstrip inline as a JPEG that decodes, numbers shown.
    index = build_report(tmp_path / "run1", tmp_path / "report")
    html = index.read_text()
    section = html[html.index('<section id="robot">'):]
    section = section[:section.index("</section>")]
    assert "Robot execution" in section and "Wilson 95 %" in section and "330" in section  # paper's 0.33 s/frame
    images = re.findall(r'src="data:(image/[a-z]+);base64,([^"]+)"', section)
    assert [mime for mime, _ in images] == ["image/jpeg"]
    strip = Image.open(io.BytesIO(base64.b64decode(images[0][1])))
    assert strip.format == "JPEG" and strip.size == (5 * 160, 120)
    assert (tmp_path / "report" / "figures" / "robot_wave.jpg").is_file()
    assert "Robot execution" in (tmp_path / "report" / "report.md").read_text()

    # Without a renderer the section says why and shows the numbers only.
    results = json.loads((tmp_path / "run1" / "results.json").read_text())
    results["robot"]["filmstrips"] = {"available": False, "renderer": "osmesa", "strips": {},
                                      "reason": "no offscreen renderer (MUJOCO_GL=osmesa): test"}
    (tmp_path / "run1" / "results.json").write_text(json.dumps(results))
    html = build_report(tmp_path / "run1", tmp_path / "report2").read_text()
    section = html[html.index('<section id="robot">'):]
    section = section[:section.index("</section>")]
    assert "No filmstrips: no offscreen renderer (MUJOCO_GL=osmesa)" in section and "data:image" not in section
    assert "Wilson 95 %" in section
