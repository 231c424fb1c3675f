"""Robot validation (src/repro/robot/): real robosuite simulation of the Kinova3, no mocks of physics.

The default suite runs every task's skill on a few fixed seeds, checks the Push and GripperInit
success tests through the simulation state, the end-to-end scoring of wrong predictions, and
the errors for a missing or broken robosuite. The 20-seed success rates are ``slow``.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from repro.config import RobotConfig
from repro.errors import ConfigError, DataError, OptionalDependencyError

ROOT = Path(__file__).resolve().parents[1]
FIXED_SEEDS = (0, 1)


def _run_python(code: str, *, env_extra: dict | None = None, timeout: int = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, **(env_extra or {})}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, env=env, timeout=timeout, cwd=ROOT,
    )


# --------------------------------------------------------------------- imports and set-up


def test_import_repro_does_not_load_robosuite():
    proc = _run_python(
        """
        import sys
        import repro, repro.config, repro.app.cli
        assert "robosuite" not in sys.modules, "import repro must stay light"
        assert "mujoco" not in sys.modules
        """
    )
    assert proc.returncode == 0, proc.stderr


def test_import_repro_robot_is_quiet_and_registers_envs():
    # No "No private macro file" warning (silenced by robosuite's macros_private.py, which
    # `make venv` writes) and none of the two known-harmless start-up warnings.
    proc = _run_python(
        """
        import repro.robot
        from robosuite.environments.base import REGISTERED_ENVS
        assert "Push" in REGISTERED_ENVS and "GripperInit" in REGISTERED_ENVS
        """
    )
    assert proc.returncode == 0, proc.stderr
    output = proc.stdout + proc.stderr
    assert "No private macro file" not in output, (
        "robosuite's private macro file is missing: run `python -m repro.robot.robosuite_setup` (make venv does)"
    )
    assert "robosuite_models" not in output
    assert output.strip() == ""


def test_write_private_macros(tmp_path, monkeypatch):
    import importlib.util

    from repro.robot import robosuite_setup

    pkg = tmp_path / "robosuite"
    pkg.mkdir()
    (pkg / "macros.py").write_text('SIMULATION_TIMESTEP = 0.002\nCONSOLE_LOGGING_LEVEL = "INFO"\n')
    spec = importlib.util.spec_from_file_location("robosuite", pkg / "__init__.py", submodule_search_locations=[str(pkg)])
    monkeypatch.setattr(robosuite_setup.importlib.util, "find_spec", lambda name: spec)

    path, written = robosuite_setup.write_private_macros()
    assert written and path == pkg / "macros_private.py"
    text = path.read_text()
    assert 'CONSOLE_LOGGING_LEVEL = "WARNING"' in text and "SIMULATION_TIMESTEP = 0.002" in text
    path.write_text("# a user's own settings\n")
    path2, written2 = robosuite_setup.write_private_macros()
    assert (path2, written2) == (path, False)
    assert path.read_text() == "# a user's own settings\n", "an existing private macro file must be kept"


def test_missing_robosuite_is_a_clear_error(monkeypatch):
    from repro.robot._deps import require_robosuite

    monkeypatch.setitem(sys.modules, "robosuite", None)  # what `import robosuite` sees when absent
    with pytest.raises(OptionalDependencyError, match=r"pip install \"robosuite==1\.5\.1\" \"mujoco>=3\.3,<3\.8\""):
        require_robosuite()


def test_unsupported_mujoco_version_is_a_clear_error(monkeypatch):
    from repro.robot import robosuite_setup

    real = robosuite_setup.metadata.version
    monkeypatch.setattr(
        robosuite_setup.metadata, "version", lambda name: "3.9.0" if name == "mujoco" else real(name)
    )
    with pytest.raises(OptionalDependencyError, match=r"mujoco 3\.9\.0 .*needs < 3\.8.*pip install"):
        robosuite_setup.check_versions()


def test_broken_robosuite_fails_repro_robot_with_one_line(tmp_path):
    # A robosuite that raises on import (as a mismatched mujoco does) shadows the real one.
    fake = tmp_path / "robosuite"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise RuntimeError('simulated broken install')\n")
    proc = subprocess.run(
        [sys.executable, "-m", "repro.app.cli", "robot", f"hydra.run.dir={tmp_path / 'out'}"],
        capture_output=True, text=True, timeout=120, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert "simulated broken install" in lines[0] and "pip install" in lines[0]
    assert not (tmp_path / "out" / "robot.json").exists()


# --------------------------------------------------------------------- config


def test_run_config_has_robot_group_and_rejects_typos():
    from conftest import compose

    from repro.config import RobotCommandConfig, RunConfig

    settings = compose("run", ["robot.enabled=true", "robot.max_steps.push=123"])
    assert isinstance(settings, RunConfig)
    assert settings.robot.enabled is True and settings.robot.max_steps.push == 123
    assert settings.robot == RobotConfig(enabled=True, max_steps=settings.robot.max_steps)
    assert compose("run").robot == RobotConfig(), "conf/robot/default.yaml must match the schema defaults"
    with pytest.raises(Exception, match="episodez"):
        compose("run", ["robot.episodez=3"])
    cmd = compose("robot_cmd", ["robot.episodes=2", "seed=7"])
    assert isinstance(cmd, RobotCommandConfig) and cmd.robot.episodes == 2 and cmd.seed == 7


def test_every_gesture_has_one_task_env_and_one_step_budget():
    """The robot's gesture-keyed tables follow the core's gesture list (data.schema.GESTURE_TASKS)."""
    from dataclasses import fields

    from repro.robot.tasks import TASK_ENVS
    from repro.config import RobotStepBudgets
    from repro.data.schema import DEFAULT_GESTURES, GESTURE_TASKS

    assert tuple(GESTURE_TASKS) == DEFAULT_GESTURES == ("wave", "pick", "stack", "push")
    assert tuple(TASK_ENVS) == DEFAULT_GESTURES
    assert tuple(f.name for f in fields(RobotStepBudgets)) == DEFAULT_GESTURES


@pytest.mark.parametrize(
    "change, match",
    [
        ({"tasks": ["jump"]}, "robot.tasks"),
        ({"tasks": []}, "robot.tasks"),
        ({"episodes": 0}, "robot.episodes"),
        ({"push_goal_distance": [0.01, 0.02]}, "push_goal_distance"),
        ({"gripper_closed_width": 0.2}, "gripper_closed_width"),
        ({"home_tolerance": 0.0}, "home_tolerance"),
    ],
)
def test_bad_robot_config_is_a_config_error(change, match):
    from repro.robot.tasks import check_config

    with pytest.raises(ConfigError, match=match):
        check_config(RobotConfig(**change))


# --------------------------------------------------------------------- skills in simulation


@pytest.fixture(scope="module")
def envs():
    from repro.robot.tasks import TaskEnvs

    with TaskEnvs(RobotConfig()) as pool:
        yield pool


@pytest.fixture(scope="module")
def fixed_results(envs):
    """Each task's episodes on FIXED_SEEDS, run once for the tests below."""
    return {(task, seed): envs.run(task, seed=seed) for task in ("wave", "pick", "stack", "push") for seed in FIXED_SEEDS}


@pytest.mark.parametrize("task", ["wave", "pick", "stack", "push"])
def test_skill_succeeds_on_fixed_seeds(fixed_results, task):
    cfg = RobotConfig()
    for seed in FIXED_SEEDS:
        result = fixed_results[task, seed]
        assert result.success, f"{task} seed {seed}: {result}"
        assert 0 < result.steps < getattr(cfg.max_steps, task), "must finish well inside its budget"


def test_task_measurements_agree_with_success(fixed_results):
    cfg = RobotConfig()
    wave = fixed_results["wave", 0].info
    assert wave["joint_error_rad"] <= cfg.home_tolerance and wave["gripper_width_m"] >= cfg.gripper_open_width
    assert wave["gripper_cycle_done"]
    assert fixed_results["pick", 0].info["cube_height_m"] > 0.04 + 0.02  # robosuite: centre 0.04 above table
    stack = fixed_results["stack", 0].info
    assert stack["a_over_b_offset_m"] < 0.02 and stack["a_height_m"] > 0.06
    push = fixed_results["push", 0].info
    assert push["cube_goal_distance_m"] <= cfg.push_goal_tolerance and not push["grasped"]


@pytest.mark.parametrize("task", ["wave", "push"])
def test_same_seed_same_episode(envs, fixed_results, task):
    before = np.random.get_state()[1].copy()
    again = envs.run(task, seed=FIXED_SEEDS[0])  # after other seeds ran in the same env
    first = fixed_results[task, FIXED_SEEDS[0]]
    assert (again.success, again.steps, again.info) == (first.success, first.steps, first.info)
    assert np.array_equal(np.random.get_state()[1], before), "the caller's global RNG must be restored"


def test_episodes_differ_between_seeds(fixed_results):
    a, b = (fixed_results["push", s].info["cube_goal_distance_m"] for s in FIXED_SEEDS)
    assert a != b


def test_step_budget_stops_the_skill(envs):
    from repro.robot.skills import run_skill

    env = envs.get("stack")
    np.random.seed(0)
    env.reset()
    assert run_skill("stack", env, max_steps=20) == 20
    assert not env._check_success()


# --------------------------------------------------------------------- success tests


def _set_cube(env, xy, z):
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    env.sim.data.set_joint_qpos(env.cube.joints[0], np.r_[xy, z, quat])
    env.sim.data.qvel[:] = 0.0
    env.sim.forward()


def test_push_success_check_through_sim_state(envs):
    env = envs.get("push")
    np.random.seed(3)
    env.reset()
    rest_z = env.table_offset[2] + env.cube_half_size
    assert not env._check_success(), "the cube starts away from the goal"
    _set_cube(env, env.goal_pos[:2], rest_z)
    assert env.cube_goal_distance() < 1e-9 and env._check_success()
    _set_cube(env, env.goal_pos[:2] + [0.02, 0.0], rest_z)
    assert env._check_success(), "0.02 m from the goal is inside the 0.03 m tolerance"
    _set_cube(env, env.goal_pos[:2] + [0.0, 0.035], rest_z)
    assert not env._check_success(), "0.035 m from the goal is outside"
    _set_cube(env, env.goal_pos[:2] + [0.2, -0.1], rest_z)
    assert not env._check_success()
    _set_cube(env, env.goal_pos[:2], rest_z + 0.05)
    assert not env._check_success(), "held above the goal is not pushed there"
    _set_cube(env, env.goal_pos[:2], rest_z)
    env.grasped = True
    assert not env._check_success(), "a cube that was grasped was not pushed"


def test_push_latches_a_real_grasp(envs):
    from repro.robot.servo import Servo
    from repro.robot.skills import _grasp

    env = envs.get("push")
    np.random.seed(4)
    env.reset()
    servo = Servo(env, max_steps=300, params=RobotConfig().skill)
    _grasp(env, servo, env.cube, lift_to=env.table_offset[2] + 0.1)
    assert env.grasped, "picking the cube up must count as a grasp"
    _set_cube(env, env.goal_pos[:2], env.table_offset[2] + env.cube_half_size)
    assert not env._check_success()


def test_gripper_init_success_needs_home_and_measured_cycle(envs):
    from repro.robot.servo import fingerpad_distance

    env = envs.get("wave")
    np.random.seed(5)
    env.reset()
    assert env.joint_error() > env.home_tolerance and not env._check_success(), "start is perturbed"
    assert env.cycle_phase == 1 and fingerpad_distance(env) >= env.open_width
    robot = env.robots[0]
    idx = robot._ref_joint_pos_indexes
    env.sim.data.qpos[idx] = env.home_qpos
    env.sim.forward()
    assert env.joint_error() == 0.0
    assert not env._check_success(), "at home but the gripper was never closed"
    env.cycle_phase = 3
    assert env._check_success()
    env.sim.data.qpos[idx] = env.home_qpos + np.r_[2 * env.home_tolerance, np.zeros(len(idx) - 1)]
    env.sim.forward()
    assert not env._check_success(), "one joint off by twice the tolerance"


def test_gripper_cycle_is_measured_not_commanded(envs):
    # Commanding "close" for one step does not close the Robotiq 85: the cycle must not advance.
    env = envs.get("wave")
    np.random.seed(6)
    env.reset()
    env.step(np.r_[np.zeros(6), 1.0])
    assert env.cycle_phase == 1
    for _ in range(30):
        env.step(np.r_[np.zeros(6), 1.0])
    assert env.cycle_phase == 2


# --------------------------------------------------------------------- end to end


def test_wrong_prediction_fails_the_intended_task():
    from scipy.stats import binomtest

    from repro.robot.validation import execute_predictions

    predictions = pd.DataFrame(
        {
            "video_id": ["v-right", "v-wrong", "v-none", "p-wrong"],
            "split": ["test", "test", "test", "people"],
            "gesture": ["wave", "pick", "wave", "push"],
            "predicted": ["wave", "wave", None, "wave"],
        }
    )
    out = execute_predictions(predictions, RobotConfig(), seed=0)
    rows = {v["video_id"]: v for v in out["videos"]}
    assert [v["video_id"] for v in out["videos"]] == list(predictions["video_id"])
    right, wrong, none, people = rows["v-right"], rows["v-wrong"], rows["v-none"], rows["p-wrong"]
    assert right["task_executed"] == "wave" and right["executed_success"] and right["success"]
    # The robot executed the (wrong) wave task, and executed it well, yet the intended pick failed.
    assert wrong["task_executed"] == "wave" and wrong["executed_success"] and not wrong["success"]
    assert wrong["steps"] > 0 and wrong["seconds"] > 0
    assert none["task_executed"] is None and none["steps"] == 0 and not none["success"]
    assert not people["success"]
    m = out["metrics"]
    assert m["task_success_rate"] == 0.25 and m["task_success_videos"] == 4
    assert m["task_success_rate_test"] == pytest.approx(1 / 3) and m["task_success_rate_people"] == 0.0
    ci = binomtest(1, 4).proportion_ci(method="wilson")
    assert (m["task_success_rate_ci_low"], m["task_success_rate_ci_high"]) == pytest.approx((ci.low, ci.high))
    assert m["executed_task_success_rate"] == 1.0
    assert all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in m.values())
    # Same seed -> same episodes.
    again = execute_predictions(predictions.iloc[[1]], RobotConfig(), seed=0)
    assert again["videos"][0]["steps"] == wrong["steps"] and again["videos"][0]["seed"] == wrong["seed"]


@pytest.mark.parametrize(
    "frame, match",
    [
        (pd.DataFrame({"video_id": ["a"], "split": ["test"], "gesture": ["wave"]}), "predicted"),
        (pd.DataFrame({"video_id": ["a"], "split": ["test"], "gesture": ["jump"], "predicted": ["wave"]}), "jump"),
        (pd.DataFrame({"video_id": ["a"], "split": ["test"], "gesture": ["wave"], "predicted": ["fly"]}), "fly"),
        (pd.DataFrame({"video_id": ["a", "a"], "split": ["test"] * 2, "gesture": ["wave"] * 2,
                       "predicted": ["wave"] * 2}), "duplicate"),
        (pd.DataFrame({"video_id": [], "split": [], "gesture": [], "predicted": []}), "no videos"),
    ],
)
def test_bad_predictions_are_data_errors(frame, match):
    from repro.robot.validation import execute_predictions

    with pytest.raises(DataError, match=match):
        execute_predictions(frame, RobotConfig(), seed=0)


def test_robot_rates_carry_textbook_wilson_intervals():
    from repro.robot.validation import _rate_metrics

    # Wilson 95 % for 19/20 and 20/20 (z = 1.96), computed by hand from the formula.
    m = _rate_metrics("rate", 19, 20)
    assert (m["rate"], m["rate_ci_low"], m["rate_ci_high"]) == pytest.approx((0.95, 0.7639, 0.9911), abs=1e-4)
    m = _rate_metrics("rate", 20, 20)
    assert (m["rate_ci_low"], m["rate_ci_high"]) == pytest.approx((0.8389, 1.0), abs=1e-4)


def test_repro_robot_command_writes_robot_json(tmp_path, tracking_env):
    import json

    from mlflow import MlflowClient

    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "repro.app.cli", "robot", "robot.episodes=1", "robot.tasks=[wave]", "seed=3",
         f"hydra.run.dir={out}"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "No private macro file" not in proc.stdout + proc.stderr
    result = json.loads((out / "robot.json").read_text())
    assert list(result["tasks"]) == ["wave"] and result["seed"] == 3
    wave = result["tasks"]["wave"]
    assert wave["episodes"] == 1 and wave["successes"] == 1 and wave["mean_steps"] > 0
    assert result["metrics"]["robot_wave_success_rate"] == 1.0
    assert "wave" in proc.stdout and "GripperInit" in proc.stdout and "1/1" in proc.stdout
    # logged to MLflow like any stage: one FINISHED run with the metrics and robot.json
    client = MlflowClient(tracking_uri=tracking_env["MLFLOW_TRACKING_URI"])
    run = client.get_run(result["mlflow"]["run_id"])
    assert run.info.status == "FINISHED"
    assert run.data.metrics["robot_wave_success_rate"] == 1.0
    assert run.data.params["robot.episodes"] == "1" and run.data.tags["repro.command"] == "robot"
    assert "robot.json" in [a.path for a in client.list_artifacts(run.info.run_id)]


# --------------------------------------------------------------------- slow: the target


@pytest.mark.slow
def test_twenty_seed_success_rate_meets_target():
    from repro.robot.validation import format_table, run_benchmark

    cfg = RobotConfig()
    result = run_benchmark(cfg, seed=0)
    print(format_table(result))
    for task, summary in result["tasks"].items():
        assert summary["episodes"] == 20
        assert summary["success_rate"] >= cfg.target_success_rate, (task, summary)


def test_offscreen_frames_are_rendered(tmp_path):
    # Headless EGL (Mesa) works on this machine; see docs/robot.md.
    from PIL import Image

    from repro.robot.frames import record_frames

    cfg = RobotConfig(tasks=["wave"], frame_width=64, frame_height=48)
    records = record_frames(cfg, seed=0, out_dir=tmp_path)
    assert records == [{"task": "wave", "seed": 0, "success": True,
                        "start": "wave_seed0_start.png", "end": "wave_seed0_end.png"}]
    start = np.asarray(Image.open(tmp_path / "wave_seed0_start.png"))
    end = np.asarray(Image.open(tmp_path / "wave_seed0_end.png"))
    assert start.shape == (48, 64, 3) and start.std() > 10, "a real picture, not a blank"
    assert not np.array_equal(start, end), "the arm moved between the two frames"
