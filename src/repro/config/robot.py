"""Schema of the robot group: simulated task episodes, skills, perception error."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List

from repro.bounds import bounded
from repro.data.schema import DEFAULT_GESTURES

__all__ = ["RobotStepBudgets", "SkillConfig", "PerceptionConfig", "RobotConfig"]



@dataclass
class RobotStepBudgets:
    """Control steps (at ``control_freq``) each task's skill may take before it is stopped.

    About three times the mean and at least 1.8 times the largest number of steps the skills took
    in 120 measured seeds per task (docs/robot.md), so a budget ends a stuck episode, not a slow one.
    """

    wave: int = bounded(250, ge=1)
    pick: int = bounded(350, ge=1)
    stack: int = bounded(600, ge=1)
    push: int = bounded(600, ge=1)


@dataclass
class SkillConfig:
    """Gains and margins of the scripted skills (units: m, rad, control steps).

    The operational-space controller takes delta actions in [-1, 1]: ±1 moves the position
    goal ±0.05 m and the orientation goal ±0.5 rad from the current pose.
    """

    gain_pos: float = bounded(10.0, gt=0)
    """Position action per metre of error (saturates at ±1, i.e. 0.05 m per step)."""
    gain_ori: float = bounded(2.0, gt=0)
    """Orientation action per radian of error."""
    reach_tol: float = bounded(0.01, gt=0)
    """Distance (m) at which a free-space waypoint counts as reached."""
    fine_tol: float = bounded(0.005, gt=0)
    """Distance (m) at which a contact waypoint (grasp, place, push start) counts as reached."""
    grip_steps: int = bounded(15, ge=1)
    """Steps a gripper command is held before moving on (the Robotiq 85 closes in about 10)."""
    hover: float = bounded(0.10, gt=0)
    """Height (m) above an object at which the gripper approaches and leaves it."""
    push_speed: float = bounded(0.03, gt=0)
    """How far (m) ahead of the pusher each push target lies; the OSC force grows with it."""
    push_stop: float = bounded(0.008, gt=0)
    """Cube-to-goal distance (m) at which pushing stops."""


@dataclass
class PerceptionConfig:
    """Error of the object-pose estimate the skills act on (a camera-based pipeline's error).

    The skills never read an object's true pose: they read the true pose plus an error drawn
    once per object and episode (a fixed bias for the whole episode, as a miscalibrated or
    biased camera estimate would give; a per-step white noise would be averaged away by the
    closed loop). The error is drawn from its own generator seeded by the episode seed, not
    from numpy's global RNG, so the scene of a seed is the same at every noise level and only
    the estimate differs (docs/robot.md).
    """

    position_sd: float = bounded(0.0, ge=0)
    """Standard deviation (m) of the Gaussian position error, per axis (x, y, z)."""
    yaw_sd_deg: float = bounded(0.0, ge=0, le=90)
    """Standard deviation (degrees) of the Gaussian error of the object's yaw (about world z)."""


@dataclass
class RobotConfig:
    """Robot validation in simulation (robosuite's Kinova Gen3, ``Kinova3``): each gesture's task.

    ``enabled`` switches the end-to-end stage of ``repro run`` (recognised gesture -> task
    episode -> success of the intended task); ``repro robot`` ignores it and always runs.
    """

    enabled: bool = False
    tasks: List[str] = field(default_factory=lambda: list(DEFAULT_GESTURES))
    """Tasks ``repro robot`` runs (gesture names)."""
    episodes: int = bounded(20, ge=1)
    """Seeded episodes per task in ``repro robot`` (seeds ``seed .. seed + episodes - 1``)."""
    control_freq: int = bounded(20, ge=1)
    """Control steps per simulated second (robosuite's default)."""
    hard_reset: bool = True
    """Rebuild the model at every reset (robosuite's default). With False, object sizes drawn
    when the environment was built are reused, so an episode's outcome would depend on the
    episodes before it."""
    max_steps: RobotStepBudgets = field(default_factory=RobotStepBudgets)
    skill: SkillConfig = field(default_factory=SkillConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    """Error of the object-pose estimate the skills use (default 0: the simulator's pose)."""
    wave_perturbation: float = bounded(0.3, ge=0, le=1)
    """Half-width (rad) of the uniform offset added to every arm joint at the start of wave."""
    home_tolerance: float = bounded(0.05, gt=0)
    """Wave success: largest |q - q_home| (rad) of any arm joint at the end."""
    gripper_open_width: float = bounded(0.10, gt=0)
    """Finger-pad distance (m) at or above which the gripper is measured open (fully open 0.110)."""
    gripper_closed_width: float = bounded(0.03, gt=0)
    """Finger-pad distance (m) at or below which it is measured closed (closed on nothing 0.015)."""
    push_goal_tolerance: float = bounded(0.03, gt=0)
    """Push success: cube centre within this distance (m) of the goal in the table plane."""
    push_goal_distance: List[float] = field(default_factory=lambda: [0.10, 0.15])
    """(low, high) cube-to-goal distance (m) drawn at reset."""
    target_success_rate: float = bounded(0.95, ge=0, le=1)
    """Success rate each task must reach in ``repro robot`` (the table marks it)."""
    frames: bool = False
    """``repro robot``: also render start/end PNG frames of each task's first episode into
    ``frames/`` of the run directory (headless OpenGL; works with EGL here, see docs/robot.md)."""
    frame_camera: str = "frontview"
    frame_width: int = bounded(480, ge=16)
    frame_height: int = bounded(360, ge=16)
    per_task: int = bounded(2, ge=1)
    """End-to-end stage of the default reproduction (:func:`repro.robot.recognised.execute_recognised`):
    recognised test clips executed per true gesture (2 x 4 episodes by default; their cost: docs/robot.md)."""
    filmstrips: bool = True
    """End-to-end stage: also render one filmstrip per task (offscreen, :func:`repro.robot.frames.filmstrips`)
    for the report's "Robot execution" section."""

