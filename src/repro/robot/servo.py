"""The end-effector servo the skills drive, the object-pose estimate they act on, the gripper's
measured opening and the grasp geometry.

Controller: robosuite's default composite controller of the Kinova3, arm ``OSC_POSE`` with
``input_type="delta"``: an action is ``[dx, dy, dz, ax, ay, az, grip]`` in [-1, 1], where
``±1`` moves the position goal by ±0.05 m and the orientation goal by ±0.5 rad (axis-angle, in
the robot base frame) from the current pose; ``grip`` -1 opens, +1 closes the Robotiq 85.

Object poses come from a :class:`PoseEstimate`: the simulator's pose plus a per-episode error
(``robot.perception``; zero by default), as a camera-based pipeline would deliver them. The
end effector's own pose is read exactly (the arm's encoders and kinematics are precise).
The skills themselves are :mod:`repro.robot.skills`.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from repro.config import SkillConfig

__all__ = ["OPEN", "CLOSE", "OutOfSteps", "PoseEstimate", "Servo", "fingerpad_distance", "yaw_rot", "grasp_yaw"]

OPEN, CLOSE = -1.0, 1.0

# Orientation of the grip site in the Kinova3's home pose, rounded: its z axis points straight
# down (from the palm to the fingertips), its x axis (the direction the fingers open along) is
# world y, its y axis is world x. Skills turn it about world z only (yaw).
_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


class OutOfSteps(Exception):
    """The skill's step budget is used up."""


class PoseEstimate:
    """Object poses as a perception pipeline reports them: the true pose plus a fixed error.

    Parameters
    ----------
    position_errors : dict of int -> ndarray of shape (3,)
        Body id -> error (m, world frame) added to that body's true position.
    yaw_errors : dict of int -> float
        Body id -> error (rad) added to that body's yaw (a turn about world z).

    Bodies not listed are reported exactly. With all errors zero the reported poses are the
    simulator's, bit for bit (nothing is added or composed), so a noise-free run is the run
    without this layer.
    """

    def __init__(self, *, position_errors: dict | None = None, yaw_errors: dict | None = None):
        self.position_errors = {int(k): np.asarray(v, dtype=float) for k, v in (position_errors or {}).items()}
        self.yaw_errors = {int(k): float(v) for k, v in (yaw_errors or {}).items()}

    def position(self, sim, body_id: int) -> np.ndarray:
        """Estimated position of a body, shape (3,), world frame."""
        pos = np.array(sim.data.body_xpos[body_id])
        err = self.position_errors.get(body_id)
        return pos if err is None or not err.any() else pos + err

    def quat(self, sim, body_id: int) -> np.ndarray:
        """Estimated orientation of a body as a (w, x, y, z) quaternion, shape (4,)."""
        quat = np.array(sim.data.body_xquat[body_id])
        yaw = self.yaw_errors.get(body_id, 0.0)
        if yaw == 0.0:
            return quat
        w, x, y, z = quat
        turned = Rotation.from_euler("z", yaw) * Rotation.from_quat([x, y, z, w])
        x, y, z, w = turned.as_quat()
        return np.array([w, x, y, z])


_EXACT = PoseEstimate()


class Servo:
    """Proportional end-effector servo with a step budget.

    Parameters
    ----------
    env : robosuite ManipulationEnv
        A single-arm environment after ``reset()``, using the default ``OSC_POSE`` arm controller.
    max_steps : int
        Control steps the skill may take.
    params : repro.config.SkillConfig
        Gains and margins.
    perception : PoseEstimate, optional
        Where object poses come from (default: exact).
    on_command : callable, optional
        Called as ``on_command(step)`` just before the ``step``-th (0-based) action is sent,
        i.e. with the state the action was computed from (frames, latency probes).
    """

    def __init__(self, env, *, max_steps: int, params: SkillConfig, perception: PoseEstimate | None = None,
                 on_command: Callable[[int], None] | None = None):
        self.env = env
        self.perception = perception or _EXACT
        self.on_command = on_command
        self.robot = env.robots[0]
        self.arm = self.robot.arms[0]
        self.site = self.robot.eef_site_id[self.arm]
        self.max_steps = int(max_steps)
        self.params = params
        self.steps = 0

    # -- state -----------------------------------------------------------------------------
    def pos(self) -> np.ndarray:
        """End-effector (grip site) position, shape (3,), world frame."""
        return np.array(self.env.sim.data.site_xpos[self.site])

    def mat(self) -> np.ndarray:
        """End-effector orientation as a rotation matrix, shape (3, 3), world frame."""
        return np.array(self.env.sim.data.site_xmat[self.site]).reshape(3, 3)

    def body_pos(self, body_id: int) -> np.ndarray:
        """Estimated position of a MuJoCo body (see :class:`PoseEstimate`), shape (3,)."""
        return self.perception.position(self.env.sim, body_id)

    def body_quat(self, body_id: int) -> np.ndarray:
        """Estimated (w, x, y, z) orientation of a MuJoCo body, shape (4,)."""
        return self.perception.quat(self.env.sim, body_id)

    # -- commands --------------------------------------------------------------------------
    def action(self, target_pos, target_mat, grip: float) -> np.ndarray:
        """One OSC action towards ``target_pos`` (3,) / ``target_mat`` (3, 3), shape (7,)."""
        p = self.params
        dpos = np.clip(p.gain_pos * (np.asarray(target_pos) - self.pos()), -1.0, 1.0)
        err = Rotation.from_matrix(np.asarray(target_mat) @ self.mat().T).as_rotvec()
        dori = np.clip(p.gain_ori * err, -1.0, 1.0)
        return np.concatenate([dpos, dori, [grip]])

    def step(self, action: np.ndarray) -> None:
        """Send one action (7,) to the environment; raise :class:`OutOfSteps` past the budget."""
        if self.steps >= self.max_steps:
            raise OutOfSteps
        if self.on_command is not None:
            self.on_command(self.steps)
        self.env.step(action)
        self.steps += 1

    def move(
        self,
        target: Callable[[], np.ndarray] | np.ndarray,
        rot: np.ndarray,
        grip: float,
        *,
        tol: float,
        max_steps: int = 200,
        until: Callable[[], bool] | None = None,
    ) -> None:
        """Servo to ``target`` (re-evaluated every step if callable) until within ``tol``.

        Stops also when ``until()`` becomes true, or after ``max_steps`` of this move (a
        waypoint that cannot be reached exactly, e.g. pressed against an object, must not
        eat the whole budget).
        """
        for _ in range(max_steps):
            goal = target() if callable(target) else target
            if np.linalg.norm(goal - self.pos()) <= tol or (until is not None and until()):
                return
            self.step(self.action(goal, rot, grip))

    def hold(self, rot: np.ndarray, grip: float, steps: int, target=None) -> None:
        """Stay at ``target`` (default: where the end effector is now) for ``steps`` steps."""
        here = self.pos() if target is None else np.asarray(target)
        for _ in range(steps):
            self.step(self.action(here, rot, grip))


def fingerpad_distance(env) -> float:
    """Distance (m) between the centres of the two finger-pad collision geoms of robot 0.

    This is the gripper opening *measured* in the simulation (Robotiq 85 on the Kinova3:
    about 0.110 m fully open, 0.015 m fully closed on nothing).

    Parameters
    ----------
    env : robosuite ManipulationEnv
        A single-arm environment after ``reset()``.

    Returns
    -------
    float
    """
    gripper = env.robots[0].gripper[env.robots[0].arms[0]]
    pads = []
    for group in ("left_fingerpad", "right_fingerpad"):
        ids = [env.sim.model.geom_name2id(name) for name in gripper.important_geoms[group]]
        pads.append(np.mean(env.sim.data.geom_xpos[ids], axis=0))
    return float(np.linalg.norm(pads[0] - pads[1]))


def yaw_rot(yaw: float) -> np.ndarray:
    """The downward gripper orientation turned by ``yaw`` rad about world z, shape (3, 3)."""
    return Rotation.from_euler("z", yaw).as_matrix() @ _DOWN


def grasp_yaw(body_quat_wxyz: np.ndarray, *, avoid: np.ndarray | None = None, at=None) -> float:
    """Gripper yaw (rad, in [-pi/2, pi/2)) that puts the fingers on two opposite faces of a box.

    A box looks the same every 90 degrees of yaw, so its yaw modulo pi/2 gives one grasp and
    that plus pi/2 the other. Without ``avoid`` the smaller rotation from home is taken.
    With ``avoid`` (a point (2,) in the table plane, e.g. a neighbouring cube) the grasp whose
    finger-opening axis points most *across* the direction from ``at`` (2,) to it is taken,
    so the open fingers (0.11 m apart, the knuckles 0.14 m) do not land on the neighbour.
    """
    w, x, y, z = body_quat_wxyz
    yaw = Rotation.from_quat([x, y, z, w]).as_euler("zyx")[0]
    first = float((yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)
    candidates = [first, first + np.pi / 2 if first < 0 else first - np.pi / 2]
    if avoid is None:
        return candidates[0]
    away = np.asarray(avoid, dtype=float) - np.asarray(at, dtype=float)
    away /= max(np.linalg.norm(away), 1e-9)
    # The fingers open along the grip site's x axis: world (-sin yaw, cos yaw) for _DOWN.
    overlap = [abs(np.array([-np.sin(c), np.cos(c)]) @ away) for c in candidates]
    return candidates[int(np.argmin(overlap))]
