"""The four tasks of the paper's gestures: environments, a config check, one seeded episode.

=========  ===============  ==========================================================
gesture    environment      success (read from the simulation state)
=========  ===============  ==========================================================
wave       ``GripperInit``  arm joints within ``home_tolerance`` of home, gripper cycle
                            open -> closed -> open observed, gripper open at the end
pick       ``Lift``         robosuite's own ``_check_success``: cube > 0.04 m above table
stack      ``Stack``        robosuite's own: cube A lifted, touching B, not grasped
push       ``Push``         cube within ``push_goal_tolerance`` of the goal in the table
                            plane, resting on the table, never grasped
=========  ===============  ==========================================================

An episode is: seed numpy's global RNG (robosuite's samplers draw from it), ``reset()``, draw
the object-pose estimate's error (:func:`pose_estimate`, its own generator), run the gesture's
scripted skill within its step budget on that estimate, then ask the environment whether the
task succeeded. The caller's global RNG state is restored afterwards.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from repro.config import RobotConfig
from repro.data.schema import DEFAULT_GESTURES
from repro.errors import ConfigError
from repro.robot._deps import require_robosuite
from repro.robot.servo import PoseEstimate, fingerpad_distance
from repro.robot.skills import run_skill

__all__ = [
    "ROBOT", "TASK_ENVS", "PERCEPTION_STREAM", "EpisodeResult", "TaskEnvs", "check_config", "check_seed",
    "make_env", "perceived_bodies", "pose_estimate", "run_episode",
]

ROBOT = "Kinova3"
"""robosuite's Kinova Gen3 with its default Robotiq 85 gripper; the skills use its geometry."""

TASK_ENVS: dict[str, str] = {"wave": "GripperInit", "pick": "Lift", "stack": "Stack", "push": "Push"}
"""Gesture -> the robosuite environment of its task (:data:`repro.data.schema.GESTURE_TASKS`;
a test holds the two keyed alike)."""

PERCEPTION_STREAM = 7
"""``spawn_key`` of the pose-error generator: ``SeedSequence(episode_seed, spawn_key=(7,))``. A
stream of its own, apart from numpy's global RNG that robosuite's scene draws use, so a seed
gives the same scene at every noise level."""

_MAX_POSITION_SD = 0.1  # m; beyond this the "estimate" misses the 4-5 cm cubes entirely
_MAX_SEED = 2**32 - 1  # numpy's legacy global RNG accepts seeds in [0, 2**32)


@dataclass
class EpisodeResult:
    """Outcome of one seeded episode of one task.

    Attributes
    ----------
    task : str
        Gesture whose task ran.
    seed : int
    success : bool
        The environment's success test at the end of the skill.
    steps : int
        Control steps the skill used.
    seconds : float
        Wall-clock time of reset + skill.
    info : dict
        Task-specific final measurements (joint error, cube distance, ...), floats and bools.
    """

    task: str
    seed: int
    success: bool
    steps: int
    seconds: float
    info: dict = field(default_factory=dict)


def check_config(cfg: RobotConfig) -> None:
    """Raise :class:`ConfigError` for values the schema's types cannot rule out.

    Parameters
    ----------
    cfg : repro.config.RobotConfig
    """
    if not isinstance(cfg, RobotConfig):
        raise ConfigError(f"robot config must be a repro.config.RobotConfig, got {type(cfg).__name__}")
    tasks = list(cfg.tasks)
    unknown = [t for t in tasks if t not in TASK_ENVS]
    if not tasks or unknown or len(set(tasks)) != len(tasks):
        raise ConfigError(
            f"robot.tasks must be distinct names among {list(DEFAULT_GESTURES)}, got {tasks}"
        )
    if cfg.episodes < 1:
        raise ConfigError(f"robot.episodes must be >= 1, got {cfg.episodes}")
    if cfg.control_freq < 1:
        raise ConfigError(f"robot.control_freq must be >= 1, got {cfg.control_freq}")
    for task in TASK_ENVS:
        budget = getattr(cfg.max_steps, task)
        if budget < 1:
            raise ConfigError(f"robot.max_steps.{task} must be >= 1, got {budget}")
    if not 0.0 <= cfg.wave_perturbation <= 1.0:
        raise ConfigError(f"robot.wave_perturbation must be in [0, 1] rad, got {cfg.wave_perturbation}")
    if not cfg.home_tolerance > 0:
        raise ConfigError(f"robot.home_tolerance must be > 0 rad, got {cfg.home_tolerance}")
    if not 0 < cfg.gripper_closed_width < cfg.gripper_open_width < 0.11:
        raise ConfigError(
            "need 0 < robot.gripper_closed_width < robot.gripper_open_width < 0.11 m (the Robotiq 85 "
            f"opens to 0.110), got {cfg.gripper_closed_width} and {cfg.gripper_open_width}"
        )
    if not cfg.push_goal_tolerance > 0:
        raise ConfigError(f"robot.push_goal_tolerance must be > 0 m, got {cfg.push_goal_tolerance}")
    dist = list(cfg.push_goal_distance)
    if len(dist) != 2 or not cfg.push_goal_tolerance < dist[0] <= dist[1] <= 0.25:
        raise ConfigError(
            "robot.push_goal_distance must be [low, high] with push_goal_tolerance < low <= high <= 0.25 m "
            f"(a goal within the tolerance would succeed without pushing), got {dist}"
        )
    if cfg.frame_width < 16 or cfg.frame_height < 16:
        raise ConfigError(f"robot.frame_width and frame_height must be >= 16 px, got {cfg.frame_width}x{cfg.frame_height}")
    if not 0.0 <= cfg.target_success_rate <= 1.0:
        raise ConfigError(f"robot.target_success_rate must be in [0, 1], got {cfg.target_success_rate}")
    per = cfg.perception
    if not 0.0 <= per.position_sd <= _MAX_POSITION_SD:
        raise ConfigError(
            f"robot.perception.position_sd must be in [0, {_MAX_POSITION_SD}] m, got {per.position_sd}"
        )
    if not 0.0 <= per.yaw_sd_deg <= 90.0:
        raise ConfigError(f"robot.perception.yaw_sd_deg must be in [0, 90] degrees, got {per.yaw_sd_deg}")
    if cfg.per_task < 1:
        raise ConfigError(f"robot.per_task must be >= 1, got {cfg.per_task}")
    sk = cfg.skill
    for name in ("gain_pos", "gain_ori", "reach_tol", "fine_tol", "hover", "push_speed", "push_stop"):
        if not getattr(sk, name) > 0:
            raise ConfigError(f"robot.skill.{name} must be > 0, got {getattr(sk, name)}")
    if sk.grip_steps < 1:
        raise ConfigError(f"robot.skill.grip_steps must be >= 1, got {sk.grip_steps}")


def check_seed(seed: int) -> int:
    """Return ``seed`` as an int, or raise :class:`ConfigError` if numpy cannot use it."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= _MAX_SEED:
        raise ConfigError(f"robot episode seed must be an integer in [0, 2**32), got {seed!r}")
    return int(seed)


def _controller_config():
    from robosuite.controllers import load_composite_controller_config

    config = load_composite_controller_config(robot=ROBOT)
    arm = config["body_parts"]["right"]
    # The skills send OSC_POSE delta actions (7 numbers); fail loudly if robosuite's default
    # for the Kinova3 ever changes.
    if arm["type"] != "OSC_POSE" or arm.get("input_type", "delta") != "delta":
        raise ConfigError(f"robosuite's default Kinova3 arm controller is {arm['type']}, expected OSC_POSE (delta)")
    return config


def make_env(task: str, cfg: RobotConfig, *, offscreen: bool = False):
    """Build the robosuite environment of ``task`` (no camera observations).

    Parameters
    ----------
    task : str
        A gesture of :data:`TASK_ENVS`.
    cfg : repro.config.RobotConfig
    offscreen : bool
        Also create an offscreen renderer (for :mod:`repro.robot.frames`; needs headless
        OpenGL, see docs/robot.md). Off for the measured episodes.

    Returns
    -------
    robosuite ManipulationEnv
    """
    suite = require_robosuite()
    import repro.robot.envs  # noqa: F401  (registers GripperInit and Push)

    check_config(cfg)
    if task not in TASK_ENVS:
        raise ConfigError(f"unknown robot task '{task}'; known: {list(TASK_ENVS)}")
    budget = getattr(cfg.max_steps, task)
    kwargs = dict(
        robots=ROBOT,
        controller_configs=_controller_config(),
        has_renderer=False,
        has_offscreen_renderer=offscreen,
        use_camera_obs=False,
        control_freq=cfg.control_freq,
        horizon=budget + 1,
        ignore_done=True,  # the skill's step budget ends an episode, not robosuite's horizon
        hard_reset=cfg.hard_reset,
    )
    if task == "wave":
        kwargs.update(
            perturbation=cfg.wave_perturbation,
            home_tolerance=cfg.home_tolerance,
            open_width=cfg.gripper_open_width,
            closed_width=cfg.gripper_closed_width,
        )
    elif task == "push":
        kwargs.update(
            goal_tolerance=cfg.push_goal_tolerance,
            goal_distance=tuple(cfg.push_goal_distance),
        )
    return suite.make(TASK_ENVS[task], **kwargs)


def _final_info(task: str, env) -> dict:
    """A few final measurements from the simulation state, for the per-episode record."""
    data = env.sim.data
    if task == "wave":
        return {
            "joint_error_rad": env.joint_error(),
            "gripper_width_m": fingerpad_distance(env),
            "gripper_cycle_done": env.cycle_phase == 3,
        }
    if task == "pick":
        table = env.model.mujoco_arena.table_offset[2]
        return {"cube_height_m": float(data.body_xpos[env.cube_body_id][2] - table)}
    if task == "stack":
        a, b = data.body_xpos[env.cubeA_body_id], data.body_xpos[env.cubeB_body_id]
        return {
            "a_over_b_offset_m": float(np.linalg.norm(a[:2] - b[:2])),
            "a_height_m": float(a[2] - env.table_offset[2]),
        }
    return {
        "cube_goal_distance_m": env.cube_goal_distance(),
        "grasped": bool(env.grasped),
        "cube_on_table": env.cube_on_table(),
    }


def perceived_bodies(task: str, env) -> list[int]:
    """MuJoCo body ids of the objects whose pose ``task``'s skill estimates, in a fixed order."""
    if task == "stack":
        return [env.cubeA_body_id, env.cubeB_body_id]
    if task in ("pick", "push"):
        return [env.cube_body_id]
    return []  # wave: no object


def pose_estimate(task: str, env, *, seed: int, cfg: RobotConfig) -> tuple[PoseEstimate, dict]:
    """The episode's object-pose estimate and its record.

    Each object of :func:`perceived_bodies` gets a position error ``position_sd * z`` (z of
    shape (3,), standard normal) and a yaw error ``yaw_sd_deg * w`` degrees (w standard
    normal), drawn once per episode from ``SeedSequence(seed, spawn_key=(PERCEPTION_STREAM,))``.
    The standard normal draws depend on the seed only, so at a seed the error points the same
    way at every noise level and grows in proportion to the sd (paired comparison of levels).

    Returns
    -------
    PoseEstimate
    dict
        JSON-ready record: ``perception_position_sd_m``, ``perception_yaw_sd_deg``,
        ``pose_error_m`` (largest position error norm over the objects, 0 without objects) and
        ``pose_yaw_error_deg`` (largest absolute yaw error).
    """
    bodies = perceived_bodies(task, env)
    rng = np.random.default_rng(np.random.SeedSequence(check_seed(seed), spawn_key=(PERCEPTION_STREAM,)))
    z = rng.standard_normal((len(bodies), 3))
    w = rng.standard_normal(len(bodies))
    per = cfg.perception
    pos_err = per.position_sd * z
    yaw_err_deg = per.yaw_sd_deg * w
    estimate = PoseEstimate(
        position_errors=dict(zip(bodies, pos_err)),
        yaw_errors=dict(zip(bodies, np.deg2rad(yaw_err_deg))),
    )
    record = {
        "perception_position_sd_m": float(per.position_sd),
        "perception_yaw_sd_deg": float(per.yaw_sd_deg),
        "pose_error_m": float(np.linalg.norm(pos_err, axis=1).max()) if bodies else 0.0,
        "pose_yaw_error_deg": float(np.abs(yaw_err_deg).max()) if bodies else 0.0,
    }
    return estimate, record


def run_episode(env, task: str, *, seed: int, cfg: RobotConfig, observe=None, on_command=None) -> EpisodeResult:
    """Reset ``env`` with ``seed``, run ``task``'s skill, and score it with the env's success test.

    Parameters
    ----------
    env : robosuite ManipulationEnv
        Built by :func:`make_env` for the same ``task``.
    task : str
    seed : int
        In [0, 2**32). The same seed gives the same episode (placements, perturbation,
        physics) whatever ran before, with ``cfg.hard_reset`` (the default).
    cfg : repro.config.RobotConfig
    observe : callable, optional
        Called as ``observe("start")`` after the reset and ``observe("end")`` after the skill
        (e.g. to render frames); its time counts in ``seconds``.
    on_command : callable, optional
        ``on_command(step)`` before every action of the skill (see :class:`repro.robot.servo.Servo`).

    Returns
    -------
    EpisodeResult
    """
    seed = check_seed(seed)
    saved = np.random.get_state()
    try:
        np.random.seed(seed)
        start = time.perf_counter()
        env.reset()
        if observe is not None:
            observe("start")
        estimate, perceived = pose_estimate(task, env, seed=seed, cfg=cfg)
        steps = run_skill(task, env, max_steps=getattr(cfg.max_steps, task), params=cfg.skill,
                          perception=estimate, on_command=on_command)
        success = bool(env._check_success())
        if observe is not None:
            observe("end")
        seconds = time.perf_counter() - start
        info = {**_final_info(task, env), **perceived}
    finally:
        # robosuite draws from numpy's global RNG; leave the caller's stream as it was.
        np.random.set_state(saved)
    return EpisodeResult(task=task, seed=seed, success=success, steps=steps, seconds=seconds, info=info)


def _warm_up(env) -> None:
    """One reset and one zero-action step, outside any timed episode.

    robosuite compiles its controller kernels with numba on first use (about 10 s in a fresh
    install, then cached on disk); without this, the first timed episode of a process would
    carry that one-off cost. The caller's global RNG state is restored, and with ``hard_reset``
    the next episode rebuilds the model, so the warm-up changes no episode's outcome.
    """
    saved = np.random.get_state()
    try:
        env.reset()
        env.step(np.zeros(env.action_dim))
    finally:
        np.random.set_state(saved)


class TaskEnvs:
    """One environment per task, built on first use and closed together (a context manager).

    Building an environment takes about 1 s, a (hard) reset about 0.1-0.2 s, so episodes of a
    task share its environment; with ``hard_reset`` each reset rebuilds the model, so episodes
    stay independent. A new environment is warmed up (:func:`_warm_up`) before its first
    episode so that episode times exclude numba's one-off compilation.

    Parameters
    ----------
    cfg : repro.config.RobotConfig
    """

    def __init__(self, cfg: RobotConfig):
        check_config(cfg)
        self.cfg = cfg
        self._envs: dict[str, object] = {}

    def get(self, task: str):
        """The environment of ``task`` (built and warmed up now if needed)."""
        if task not in self._envs:
            env = make_env(task, self.cfg)
            _warm_up(env)
            self._envs[task] = env
        return self._envs[task]

    def run(self, task: str, *, seed: int) -> EpisodeResult:
        """One episode of ``task`` with ``seed`` (see :func:`run_episode`)."""
        return run_episode(self.get(task), task, seed=seed, cfg=self.cfg)

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()

    def __enter__(self) -> "TaskEnvs":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
