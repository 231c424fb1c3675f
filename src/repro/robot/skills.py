"""Scripted closed-loop skills for the four tasks, on robosuite's operational-space controller.

Every skill re-reads the simulation state (end-effector pose, object poses) at every control
step and sends a proportional command towards its current waypoint, so it corrects drift and
disturbances rather than replaying a fixed trajectory. Nothing is learned.

The servo, its pose estimate and the grasp geometry are :mod:`repro.robot.servo`.

A skill returns the number of control steps it used; it stops early when it runs out of its
step budget (:class:`OutOfSteps` is caught by :func:`run_skill`). Whether the task succeeded is
never decided here: the caller asks the environment (``env._check_success()``).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from repro.robot.servo import CLOSE, OPEN, OutOfSteps, PoseEstimate, Servo, grasp_yaw, yaw_rot
from repro.config import SkillConfig

__all__ = ["run_skill", "SKILLS", "wave_skill", "pick_skill", "stack_skill", "push_skill"]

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


def _grasp(env, servo: Servo, obj, *, lift_to: float, avoid_body: int | None = None,
           attempts: int = 3) -> np.ndarray:
    """Pick up the box ``obj`` (a robosuite object): hover, descend, close, lift to ``lift_to`` (m).

    Closed loop over attempts: after lifting, the box must have risen with the hand (it is
    more than 2 cm above where it lay and both finger pads touch it, robosuite's
    ``_check_grasp``); otherwise the gripper opens, rises and tries again from the box's new
    pose. Returns the gripper orientation used, shape (3, 3).
    """
    p = servo.params
    body_id = env.sim.model.body_name2id(obj.root_body)
    rot = yaw_rot(0.0)
    for _ in range(attempts):
        start_z = servo.body_pos(body_id)[2]
        avoid = None if avoid_body is None else servo.body_pos(avoid_body)[:2]
        rot = yaw_rot(grasp_yaw(servo.body_quat(body_id), avoid=avoid, at=servo.body_pos(body_id)[:2]))
        above = lambda: servo.body_pos(body_id) + [0.0, 0.0, p.hover]  # noqa: E731
        servo.move(above, rot, OPEN, tol=p.reach_tol)
        servo.move(lambda: servo.body_pos(body_id), rot, OPEN, tol=p.fine_tol, max_steps=80)
        servo.hold(rot, CLOSE, p.grip_steps)
        here = servo.pos()
        servo.move(np.array([here[0], here[1], lift_to]), rot, CLOSE, tol=p.reach_tol)
        lifted = servo.body_pos(body_id)[2] > start_z + 0.02
        if lifted and env._check_grasp(gripper=servo.robot.gripper, object_geoms=obj):
            return rot
        servo.hold(rot, OPEN, p.grip_steps)
    return rot


def pick_skill(env, servo: Servo) -> None:
    """Pick up the cube of robosuite's ``Lift`` and hold it 0.10 m above the table."""
    table_z = env.model.mujoco_arena.table_offset[2]
    rot = _grasp(env, servo, env.cube, lift_to=table_z + 0.02 + 0.10)
    servo.hold(rot, CLOSE, 5)


def stack_skill(env, servo: Servo) -> None:
    """Put cube A on cube B in robosuite's ``Stack``, release it and move away."""
    p = servo.params
    table_z = env.table_offset[2]
    a_half = env.cubeA.size[2]
    b_top = lambda: servo.body_pos(env.cubeB_body_id)[2] + env.cubeB.size[2]  # noqa: E731
    rot = _grasp(env, servo, env.cubeA, lift_to=table_z + 0.05 + p.hover, avoid_body=env.cubeB_body_id)
    # Where A sits in the hand, measured once after the grasp: the grip site must be this far
    # from A's centre when A is over (and then on) B. Measured once, not every step: if A
    # slipped out, a per-step offset would chase the fallen cube's height upwards.
    grip_offset = servo.pos() - servo.body_pos(env.cubeA_body_id)
    carry_z = table_z + 0.05 + p.hover
    carry = lambda: np.r_[servo.body_pos(env.cubeB_body_id)[:2] + grip_offset[:2], carry_z]  # noqa: E731
    servo.move(carry, rot, CLOSE, tol=p.reach_tol)

    def place() -> np.ndarray:
        b = servo.body_pos(env.cubeB_body_id)
        return np.r_[b[:2], b_top() + a_half + 0.005] + grip_offset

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

    u = u0
    for _ in range(400):
        remaining = goal - cube()
        dist = float(np.linalg.norm(remaining))
        if dist <= p.push_stop or remaining @ u0 <= 0.0:
            break
        # Re-aim only while the goal is far: close to it, a few millimetres of sideways error
        # would swing the direction (and the pusher) around the cube.
        if dist > 3 * p.push_stop:
            u = remaining / dist
        here = servo.pos()[:2]
        err = (cube() - contact * u) - here
        along = float(err @ u)
        lateral = err - along * u
        # Close a gap to the cube at full speed, then press on: the OSC's force is proportional
        # to the offset, so push_speed must be large enough to overcome the cube's friction.
        # The gripper keeps its initial yaw: turning it while in contact knocks the cube.
        step_xy = here + max(along, 0.0) * u + p.push_speed * u + lateral
        servo.step(servo.action(np.r_[step_xy, push_z], rot, CLOSE))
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


def run_skill(gesture: str, env, *, max_steps: int, params: SkillConfig | None = None,
              perception: PoseEstimate | None = None, on_command: Callable[[int], None] | None = None) -> int:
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
    perception : PoseEstimate, optional
        Object-pose estimate the skill acts on (default: the simulator's exact poses).
    on_command : callable, optional
        ``on_command(step)`` before every action (see :class:`Servo`).

    Returns
    -------
    int
    """
    servo = Servo(env, max_steps=max_steps, params=params or SkillConfig(), perception=perception,
                  on_command=on_command)
    try:
        SKILLS[gesture](env, servo)
    except OutOfSteps:
        pass
    return servo.steps
