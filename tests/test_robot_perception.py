"""Perception error of the robot skills (robot.perception) and the noise ablation (real simulation).

The skills act on a noisy object-pose estimate; these tests check the error is seeded, scales
with its sd, leaves the scene alone, really reaches the skill (a large error makes the grasp
miss), is recorded per episode, and that ``experiment=ablation_robot_noise`` turns a sweep into
success rate vs noise with the collapse level.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from repro.config import PerceptionConfig, RobotConfig
from repro.errors import ConfigError, DataError

ROOT = Path(__file__).resolve().parents[1]


def _cfg(position_sd=0.0, yaw_sd_deg=0.0, **kw) -> RobotConfig:
    return RobotConfig(perception=PerceptionConfig(position_sd=position_sd, yaw_sd_deg=yaw_sd_deg), **kw)


@pytest.fixture(scope="module")
def pick_env():
    from repro.robot.tasks import TaskEnvs

    with TaskEnvs(RobotConfig()) as envs:
        yield envs.get("pick")


@pytest.mark.parametrize(
    "perception, match",
    [
        (PerceptionConfig(position_sd=-0.001), "position_sd"),
        (PerceptionConfig(position_sd=0.5), "position_sd"),
        (PerceptionConfig(yaw_sd_deg=-1.0), "yaw_sd_deg"),
        (PerceptionConfig(yaw_sd_deg=120.0), "yaw_sd_deg"),
    ],
)
def test_bad_perception_config_is_a_config_error(perception, match):
    from repro.robot.tasks import check_config

    with pytest.raises(ConfigError, match=match):
        check_config(RobotConfig(perception=perception))


def test_pose_error_is_seeded_scales_with_sd_and_is_exact_at_zero(pick_env):
    from repro.robot.tasks import pose_estimate

    env = pick_env
    np.random.seed(4)
    env.reset()
    body = env.cube_body_id
    true_pos = np.array(env.sim.data.body_xpos[body])
    true_quat = np.array(env.sim.data.body_xquat[body])

    est0, rec0 = pose_estimate("pick", env, seed=4, cfg=_cfg())
    assert np.array_equal(est0.position(env.sim, body), true_pos)  # bit-identical, not approx
    assert np.array_equal(est0.quat(env.sim, body), true_quat)
    assert rec0["pose_error_m"] == 0.0 and rec0["perception_position_sd_m"] == 0.0

    est1, rec1 = pose_estimate("pick", env, seed=4, cfg=_cfg(0.005, 2.0))
    est2, rec2 = pose_estimate("pick", env, seed=4, cfg=_cfg(0.010, 4.0))
    again, _ = pose_estimate("pick", env, seed=4, cfg=_cfg(0.010, 4.0))
    other, _ = pose_estimate("pick", env, seed=5, cfg=_cfg(0.010, 4.0))
    e1 = est1.position(env.sim, body) - true_pos
    e2 = est2.position(env.sim, body) - true_pos
    assert np.linalg.norm(e1) > 0
    np.testing.assert_allclose(e2, 2 * e1, rtol=1e-12)  # same draw, scaled by the sd
    assert rec2["pose_error_m"] == pytest.approx(np.linalg.norm(e2), rel=1e-12)
    assert rec2["pose_yaw_error_deg"] == pytest.approx(2 * rec1["pose_yaw_error_deg"], rel=1e-12)
    assert np.array_equal(again.position(env.sim, body), est2.position(env.sim, body))
    assert not np.allclose(other.position(env.sim, body), est2.position(env.sim, body))
    # The yaw error turns the estimated orientation about world z by the recorded angle.
    from scipy.spatial.transform import Rotation

    def yaw(q):
        w, x, y, z = q
        return Rotation.from_quat([x, y, z, w]).as_euler("zyx")[0]

    turn = np.rad2deg(yaw(est2.quat(env.sim, body)) - yaw(true_quat))
    assert abs((turn + 180) % 360 - 180) == pytest.approx(rec2["pose_yaw_error_deg"], rel=1e-9)


def test_noise_leaves_the_scene_and_reaches_the_skill(pick_env):
    from repro.robot.tasks import run_episode

    env = pick_env
    starts = {}

    def runner(cfg, key):
        def observe(moment):
            if moment == "start":
                starts[key] = np.array(env.sim.data.body_xpos[env.cube_body_id])
        return run_episode(env, "pick", seed=3, cfg=cfg, observe=observe)

    exact = runner(_cfg(), "exact")
    # A 5 cm sd per axis; at seed 3 the draw is (-2.05, -0.05, 0.04) sd: the estimate is 10 cm
    # off along x, so the fingers close beside the 4 cm cube.
    far = runner(_cfg(position_sd=0.05), "far")
    assert np.array_equal(starts["exact"], starts["far"]), "the scene of a seed must not depend on the noise"
    assert exact.success and exact.info["pose_error_m"] == 0.0
    assert far.info["perception_position_sd_m"] == 0.05 and far.info["pose_error_m"] > 0.05
    assert not far.success, far.info
    # Same noise, same seed -> the same episode, bit for bit.
    twice = runner(_cfg(position_sd=0.05), "far2")
    assert (twice.steps, twice.info) == (far.steps, far.info)


# --------------------------------------------------------------------- noise curve (pure)


def _records(task, sd, successes, n):
    return [{"task": task, "success": i < successes, "perception_position_sd_m": sd} for i in range(n)]


def test_noise_curve_rates_intervals_and_collapse():
    from repro.app.robot_ablation import noise_curve
    from repro.evaluation.stats import proportion_interval

    records = (
        _records("pick", 0.0, 10, 10) + _records("pick", 0.01, 6, 10) + _records("pick", 0.005, 9, 10)
        + _records("pick", 0.02, 1, 10)
        + _records("wave", 0.0, 10, 10) + _records("wave", 0.02, 5, 10)
    )
    curve = noise_curve(records)
    assert curve["levels_m"] == [0.0, 0.005, 0.01, 0.02]
    pick = curve["tasks"]["pick"]
    assert [lv["sd_m"] for lv in pick["levels"]] == [0.0, 0.005, 0.01, 0.02]
    assert [lv["successes"] for lv in pick["levels"]] == [10, 9, 6, 1]
    for lv in pick["levels"]:
        assert (lv["ci_low"], lv["ci_high"]) == pytest.approx(proportion_interval(lv["successes"], lv["episodes"]))
    assert pick["collapse_sd_m"] == 0.02 and pick["collapse_certain"]  # 1/10: upper bound 0.40 < 0.5
    # 5/10 is not below 0.5: no collapse measured.
    assert curve["tasks"]["wave"]["collapse_sd_m"] is None and not curve["tasks"]["wave"]["collapse_certain"]
    assert noise_curve(records, collapse_rate=0.7)["tasks"]["pick"]["collapse_sd_m"] == 0.01


def test_noise_curve_skips_unexecuted_videos_and_rejects_bad_records():
    from repro.app.robot_ablation import noise_curve

    # End-to-end records: the executed task's own success counts (a wrong prediction executed well
    # is a success of the skill), videos with nothing executed are no episode.
    videos = [{"task_executed": "pick", "success": False, "executed_success": True, "perception_position_sd_m": 0.0},
              {"task_executed": None, "success": False, "executed_success": False, "perception_position_sd_m": 0.0}]
    level = noise_curve(videos)["tasks"]["pick"]["levels"][0]
    assert (level["episodes"], level["successes"]) == (1, 1)
    with pytest.raises(DataError, match="no episode"):
        noise_curve([])
    with pytest.raises(DataError, match="perception_position_sd_m"):
        noise_curve([{"task": "pick", "success": True}])
    with pytest.raises(DataError, match="boolean 'success'"):
        noise_curve([{"task": "pick", "success": "yes", "perception_position_sd_m": 0.0}])


def test_load_episode_records_names_a_bad_file(tmp_path):
    from repro.app.robot_ablation import load_episode_records

    with pytest.raises(DataError, match="no \\*/robot.json"):
        load_episode_records(tmp_path)
    (tmp_path / "0").mkdir()
    (tmp_path / "0" / "robot.json").write_text("{\"tasks\": {}}")
    with pytest.raises(DataError, match="0/robot.json"):
        load_episode_records(tmp_path)


# --------------------------------------------------------------------- the ablation, tiny budget


def test_ablation_robot_noise_sweep_writes_noise_curve(tmp_path):
    """`repro robot -m experiment=ablation_robot_noise` at 1 episode x 2 levels x pick (seed 3:
    the 5 cm level's estimate is 10 cm off, see test_noise_leaves_the_scene_and_reaches_the_skill)."""
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [sys.executable, "-m", "repro.app.cli", "robot", "-m", "experiment=ablation_robot_noise",
         "seed=3", "robot.episodes=1", "robot.tasks=[pick]", "robot.perception.position_sd=0,0.05", "tracking=none",
         f"hydra.sweep.dir={sweep}"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    curve = json.loads((sweep / "noise_curve.json").read_text())
    pick = curve["tasks"]["pick"]
    assert [(lv["sd_m"], lv["episodes"], lv["successes"]) for lv in pick["levels"]] == [(0.0, 1, 1), (0.05, 1, 0)]
    assert pick["collapse_sd_m"] == 0.05
    # each job's robot.json records the noise of every episode
    for job, sd in (("0", 0.0), ("1", 0.05)):
        table = json.loads((sweep / job / "robot.json").read_text())["episode_table"]
        assert [row["perception_position_sd_m"] for row in table] == [sd]
    assert "collapses at" in proc.stdout and "50 mm" in proc.stdout
    # `repro report` on the sweep directory: the noise section, its table and the plotted curve
    from PIL import Image

    from repro.app.report.build import build_report

    index = build_report(sweep, tmp_path / "report")
    html = index.read_text()
    assert "success rate vs perception noise" in html and "50 mm (not certain)" in html
    assert "1/1 [0.21, 1.00]" in html and "0/1 [0.00, 0.79]" in html
    image = Image.open(tmp_path / "report" / "figures" / "robot_noise_curve.png")
    assert image.size[0] > 300 and "data:image/png;base64," in html
