"""Scripted closed-loop skills for the four tasks, on robosuite's operational-space controller.

Every skill re-reads the simulation state (end-effector pose, object poses) at every control
step and sends a proportional command towards its current waypoint, so it corrects drift and
disturbances rather than replaying a fixed trajectory. Nothing is learned.

Controller: robosuite's default composite controller of the Kinova3, arm ``OSC_POSE`` with
``input_type="delta"``: an action is ``[dx, dy, dz, ax, ay, az, grip]`` in [-1, 1], where
``±1`` moves the position goal by ±0.05 m and the orientation goal by ±0.5 rad (axis-angle, in
the robot base frame) from the current pose; ``grip`` -1 opens, +1 closes the Robotiq 85.

A skill returns the number of control steps it used; it stops early when it runs out of its
step budget (:class:`OutOfSteps` is caught by :func:`run_skill`). Whether the task succeeded is
never decided here: the caller asks the environment (``env._check_success()``).
"""
from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation

from repro.config import SkillConfig

__all__ = [
    "OutOfSteps", "Servo", "run_skill", "SKILLS",
    "wave_skill", "pick_skill", "stack_skill", "push_skill",
]

OPEN, CLOSE = -1.0, 1.0

# Orientation of the grip site in the Kinova3's home pose, rounded: its z axis points straight
# down (from the palm to the fingertips), its x axis (the direction the fingers open along) is
# world y, its y axis is world x. Skills turn it about world z only (yaw).
_DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


class OutOfSteps(Exception):
    """The skill's step budget is used up."""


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
    """

    def __init__(self, env, *, max_steps: int, params: SkillConfig):
        self.env = env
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
        """Position of a MuJoCo body, shape (3,)."""
        return np.array(self.env.sim.data.body_xpos[body_id])

    # -- commands --------------------------------------------------------------------------
    def action(self, target_pos, target_mat, grip: float) -> np.ndarray:
        """One OSC action towards ``target_pos`` (3,) / ``target_mat`` (3, 3), shape (7,)."""
        p = self.params
        dpos = np.clip(p.gain_pos * (np.asarray(target_pos) - self.pos()), -1.0, 1.0)
        err = Rotation.from_matrix(np.asarray(target_mat) @ self.mat().T).as_rotvec()
        dori = np.clip(p.gain_ori * err, -1.0, 1.0)
        return np.concatenate([dpos, dori, [grip]])

    def step(self, action: np.ndarray) -> None:
        if self.steps >= self.max_steps:
            raise OutOfSteps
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


def yaw_rot(yaw: float) -> np.ndarray:
    """The downward gripper orientation turned by ``yaw`` rad about world z, shape (3, 3)."""
    return Rotation.from_euler("z", yaw).as_matrix() @ _DOWN


def grasp_yaw(body_quat_wxyz: np.ndarray) -> float:
    """Gripper yaw (rad, in [-pi/4, pi/4]) that puts the fingers on two faces of a box.

    A cube looks the same every 90 degrees of yaw, so the smallest rotation from the home
    orientation that aligns the fingers with its faces is the cube's yaw modulo pi/2.
    """
    w, x, y, z = body_quat_wxyz
    yaw = Rotation.from_quat([x, y, z, w]).as_euler("zyx")[0]
    return float((yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)


def _body_quat(env, body_id: int) -> np.ndarray:
    return np.array(env.sim.data.body_xquat[body_id])


# ------------------------------------------------------------------------------- skills


def wave_skill(env, servo: Servo) -> None:
    """Gripper initialisation (GripperInit env): home pose, then open-close-open.

    The home end-effector pose is computed from the simulation by forward kinematics of the
    home joint vector; the OSC null-space target is set to the home joints, so the redundant
    seventh degree of freedom (the elbow) also returns home, not just the end effector.
    """
    sim, robot = env.sim, servo.robot
    idx = robot._ref_joint_pos_indexes
    saved = sim.get_state()
    sim.data.qpos[idx] = env.home_qpos
    sim.forward()
    home_pos, home_mat = servo.pos(), servo.mat()
    sim.set_state(saved)
    sim.forward()
    robot.part_controllers[servo.arm].update_initial_joints(env.home_qpos)

    at_home = lambda: env.joint_error() <= 0.5 * env.home_tolerance  # noqa: E731
    servo.move(home_pos, home_mat, OPEN, tol=0.002, max_steps=150, until=at_home)
    # Wait for the last joints to settle (the null-space pull is slower than the OSC task).
    for _ in range(100):
        if at_home():
            break
        servo.step(servo.action(home_pos, home_mat, OPEN))
    servo.hold(home_mat, OPEN, 3, target=home_pos)
    for grip, reached in ((CLOSE, lambda: env.cycle_phase >= 2), (OPEN, lambda: env.cycle_phase >= 3)):
        for _ in range(40):
            if reached():
                break
            servo.step(servo.action(home_pos, home_mat, grip))
    servo.hold(home_mat, OPEN, 3, target=home_pos)


def _grasp(env, servo: Servo, body_id: int, *, lift_to: float) -> np.ndarray:
    """Pick up the box ``body_id``: hover, descend, close, lift to height ``lift_to`` (m).

    Returns the gripper orientation used, shape (3, 3).
    """
    p = servo.params
    rot = yaw_rot(grasp_yaw(_body_quat(env, body_id)))
    above = lambda: servo.body_pos(body_id) + [0.0, 0.0, p.hover]  # noqa: E731
    servo.move(above, rot, OPEN, tol=p.reach_tol)
    servo.move(lambda: servo.body_pos(body_id), rot, OPEN, tol=p.fine_tol, max_steps=80)
    servo.hold(rot, CLOSE, p.grip_steps)
    start = servo.pos()
    servo.move(np.array([start[0], start[1], lift_to]), rot, CLOSE, tol=p.reach_tol)
    return rot


def pick_skill(env, servo: Servo) -> None:
    """Pick up the cube of robosuite's ``Lift`` and hold it 0.10 m above the table."""
    table_z = env.model.mujoco_arena.table_offset[2]
    rot = _grasp(env, servo, env.cube_body_id, lift_to=table_z + 0.02 + 0.10)
    servo.hold(rot, CLOSE, 5)


def stack_skill(env, servo: Servo) -> None:
    """Put cube A on cube B in robosuite's ``Stack``, release it and move away."""
    p = servo.params
    table_z = env.table_offset[2]
    a_half = env.cubeA.size[2]
    b_top = lambda: servo.body_pos(env.cubeB_body_id)[2] + env.cubeB.size[2]  # noqa: E731
    rot = _grasp(env, servo, env.cubeA_body_id, lift_to=table_z + 0.05 + p.hover)
    # The grip site sits at the centre of the grasped cube (it descended onto it), so the cube
    # is over B when the site is; keep the carrying height until it is.
    carry = lambda: np.r_[servo.body_pos(env.cubeB_body_id)[:2], table_z + 0.05 + p.hover]  # noqa: E731
    servo.move(carry, rot, CLOSE, tol=p.reach_tol)
    def place() -> np.ndarray:
        # Where the grip site must be for cube A to rest 5 mm above B's top face, centred on
        # B: corrects for where A actually sits in the hand (it can slip a few mm).
        site, a = servo.pos(), servo.body_pos(env.cubeA_body_id)
        b = servo.body_pos(env.cubeB_body_id)
        return np.r_[b[:2] + (site[:2] - a[:2]), b_top() + a_half + 0.005 + (site[2] - a[2])]

    servo.move(place, rot, CLOSE, tol=p.fine_tol, max_steps=100)
    servo.hold(rot, OPEN, p.grip_steps)
    up = servo.pos() + [0.0, 0.0, 0.08]
    servo.move(up, rot, OPEN, tol=p.reach_tol, max_steps=60)


def _push_yaw(u: np.ndarray) -> float:
    """Gripper yaw (rad, in [-pi/2, pi/2)) that turns the closed fingertips' wide side onto ``u``.

    The closed fingertips form a block 4 cm along the grip site's x axis (the opening
    direction) and 2 cm along its y axis, which is world x at yaw 0: turning the site's y axis
    onto the push direction makes the wide side push. The block is symmetric front to back,
    so the yaw only matters modulo pi.
    """
    yaw = float(np.arctan2(u[1], u[0]))
    return (yaw + np.pi / 2) % np.pi - np.pi / 2


def push_skill(env, servo: Servo) -> None:
    """Push the cube of the ``Push`` env onto its goal with the closed gripper's fingertips.

    The two closed fingertips, side by side across the push direction, form a flat pusher
    (a single fingertip would be a point contact that lets the cube spin away). Every step the
    push direction ``u`` is re-aimed from the cube's current position to the goal, and the
    pusher (a) advances along ``u`` at ``push_speed`` m/step from where *it* is and (b) moves
    sideways onto the line behind the cube, which shifts the contact point on the cube's face
    and steers the cube back when it slides off the line. Advancing from the pusher's own
    position matters: a target defined relative to the cube only moves as far as the cube
    already did, so the cube's friction would decide the direction. Pushing stops when the
    cube is on the goal or has passed it (a push can never bring it back).
    """
    p = servo.params
    table_z = env.table_offset[2]
    h = env.cube_half_size
    goal = np.asarray(env.goal_pos[:2])
    cube = lambda: servo.body_pos(env.cube_body_id)[:2]  # noqa: E731

    def direction() -> np.ndarray:
        d = goal - cube()
        return d / max(np.linalg.norm(d), 1e-9)

    u0 = direction()
    push_z = table_z + 0.015  # fingertips 8 mm above the table (they reach 7 mm below the site)
    standoff = h + 0.04  # grip site to cube centre when approaching (clear of the cube)
    contact = h + 0.011  # grip site to cube centre with the fingertips on the face

    rot = yaw_rot(_push_yaw(u0))
    pre = np.r_[cube() - standoff * u0, push_z]
    servo.hold(rot, CLOSE, p.grip_steps, target=servo.pos())
    servo.move(pre + [0.0, 0.0, p.hover], rot, CLOSE, tol=p.reach_tol)
    servo.move(pre, rot, CLOSE, tol=p.fine_tol, max_steps=80)

    for _ in range(400):
        remaining = goal - cube()
        if np.linalg.norm(remaining) <= p.push_stop or remaining @ u0 <= 0.0:
            break
        u = direction()
        here = servo.pos()[:2]
        err = (cube() - contact * u) - here
        along = float(err @ u)
        lateral = err - along * u
        # Close a gap to the cube at full speed, then press on: the OSC's force is proportional
        # to the offset, so push_speed must be large enough to overcome the cube's friction.
        step_xy = here + max(along, 0.0) * u + p.push_speed * u + lateral
        servo.step(servo.action(np.r_[step_xy, push_z], yaw_rot(_push_yaw(u)), CLOSE))
    # Back off along the push line, then lift, so the fingers do not drag the cube.
    back = np.r_[servo.pos()[:2] - 0.03 * u0, push_z]
    servo.move(back, rot, CLOSE, tol=p.reach_tol, max_steps=30)
    servo.move(back + [0.0, 0.0, p.hover], rot, CLOSE, tol=p.reach_tol, max_steps=60)


SKILLS: dict[str, Callable] = {
    "wave": wave_skill,
    "pick": pick_skill,
    "stack": stack_skill,
    "push": push_skill,
}
"""Gesture -> scripted skill."""


def run_skill(gesture: str, env, *, max_steps: int, params: SkillConfig | None = None) -> int:
    """Run the skill of ``gesture`` in a freshly reset ``env``; return the control steps used.

    Parameters
    ----------
    gesture : str
        One of ``SKILLS``.
    env : robosuite ManipulationEnv
        The task's environment (see :mod:`repro.robot.tasks`), just reset.
    max_steps : int
        Step budget; the skill stops where it is when it is used up.
    params : repro.config.SkillConfig, optional
        Gains and margins (default: ``SkillConfig()``).

    Returns
    -------
    int
    """
    servo = Servo(env, max_steps=max_steps, params=params or SkillConfig())
    try:
        SKILLS[gesture](env, servo)
    except OutOfSteps:
        pass
    return servo.steps
