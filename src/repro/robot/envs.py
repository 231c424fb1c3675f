"""Two robosuite environments this project adds: ``GripperInit`` (the wave task) and ``Push``.

robosuite ships ``Lift`` (the pick task) and ``Stack`` but nothing for the paper's other two
gestures. Both classes here derive from robosuite's ``ManipulationEnv``; robosuite's ``EnvMeta``
metaclass registers every subclass by name when the class is created, so importing this module
(``import repro.robot`` does) makes ``suite.make("Push", robots="Kinova3")`` work.

Randomness follows robosuite's convention (its placement samplers and robot initialisation
noise draw from numpy's *global* RNG), so one ``np.random.seed(s)`` before ``reset()`` fixes a
whole episode. Success tests read the simulation state only, never the commands sent.
"""
from __future__ import annotations

import numpy as np

from repro.robot._deps import require_robosuite

require_robosuite()

from robosuite.environments.manipulation.manipulation_env import ManipulationEnv  # noqa: E402
from robosuite.models.arenas import TableArena  # noqa: E402
from robosuite.models.objects import BoxObject  # noqa: E402
from robosuite.models.tasks import ManipulationTask  # noqa: E402
from robosuite.utils.mjcf_utils import CustomMaterial, new_site  # noqa: E402
from robosuite.utils.observables import Observable, sensor  # noqa: E402
from robosuite.utils.placement_samplers import UniformRandomSampler  # noqa: E402

from repro.robot.servo import fingerpad_distance  # noqa: E402

__all__ = ["GripperInit", "Push"]

# The table both environments stand on: robosuite's Lift/Stack table (size, friction, height).
_TABLE_OFFSET = (0.0, 0.0, 0.8)
_TABLE_FULL_SIZE = (0.8, 0.8, 0.05)
_TABLE_FRICTION = (1.0, 5e-3, 1e-4)


def _set_table(env, *, full_size, friction) -> None:
    """Give ``env`` the table attributes :func:`_table_arena` and the tasks read (height fixed)."""
    env.table_full_size = full_size
    env.table_friction = friction
    env.table_offset = np.array(_TABLE_OFFSET)


def _table_arena(env) -> TableArena:
    """The table of robosuite's Lift/Stack, with robot 0 placed at its edge as they do."""
    xpos = env.robots[0].robot_model.base_xpos_offset["table"](env.table_full_size[0])
    env.robots[0].robot_model.set_base_xpos(xpos)
    arena = TableArena(
        table_full_size=env.table_full_size,
        table_friction=env.table_friction,
        table_offset=env.table_offset,
    )
    arena.set_origin([0, 0, 0])
    return arena


class GripperInit(ManipulationEnv):
    """Wave gesture: bring a perturbed arm back to its home pose and cycle the gripper.

    At reset every arm joint is moved by an independent uniform offset in
    ``[-perturbation, perturbation]`` rad from the robot's home configuration (``init_qpos``),
    re-drawn until the end effector is at least ``min_clearance`` above the table so the start
    is collision free. The gripper starts at robosuite's initial (open) configuration.

    The environment watches the measured gripper opening (:func:`~repro.robot.servo.fingerpad_distance`) after
    every control step and records the cycle open -> closed -> open. Success
    (:meth:`_check_success`) is: that cycle has been observed, the gripper is measured open now,
    and every arm joint is within ``home_tolerance`` rad of home.

    Parameters
    ----------
    robots : str
        A single-arm robot, e.g. ``"Kinova3"``.
    perturbation : float
        Half-width (rad) of the uniform joint offset applied at reset.
    home_tolerance : float
        Largest allowed |q - q_home| (rad) of any arm joint for success.
    open_width, closed_width : float
        Finger-pad distance (m) at or above which the gripper counts as open, and at or
        below which it counts as closed.
    min_clearance : float
        Minimum height (m) of the end effector above the table top in a perturbed start.
    **kwargs
        Passed to robosuite's ``ManipulationEnv`` (``controller_configs``, ``control_freq``,
        ``has_renderer``, ``horizon``, ...).
    """

    def __init__(
        self,
        robots,
        *,
        perturbation: float = 0.3,
        home_tolerance: float = 0.05,
        open_width: float = 0.10,
        closed_width: float = 0.03,
        min_clearance: float = 0.08,
        table_full_size=_TABLE_FULL_SIZE,
        table_friction=_TABLE_FRICTION,
        initialization_noise=None,
        use_camera_obs: bool = False,
        **kwargs,
    ):
        if not perturbation >= 0:
            raise ValueError(f"perturbation must be >= 0 rad, got {perturbation}")
        if not 0 < closed_width < open_width:
            raise ValueError(
                f"need 0 < closed_width < open_width, got closed_width={closed_width}, "
                f"open_width={open_width}"
            )
        self.perturbation = float(perturbation)
        self.home_tolerance = float(home_tolerance)
        self.open_width = float(open_width)
        self.closed_width = float(closed_width)
        self.min_clearance = float(min_clearance)
        _set_table(self, full_size=table_full_size, friction=table_friction)
        self.home_qpos: np.ndarray | None = None
        self.cycle_phase = 0
        """0: not yet seen open, 1: seen open, 2: then seen closed, 3: then seen open again."""
        # initialization_noise=None: the home pose is exactly init_qpos; the perturbation
        # is drawn here, so its size is a parameter of the task rather than robosuite's default.
        super().__init__(
            robots=robots,
            initialization_noise=initialization_noise,
            use_camera_obs=use_camera_obs,
            **kwargs,
        )

    def reward(self, action=None):
        """Sparse: 1 on success, else 0."""
        return float(self._check_success())

    def _load_model(self):
        super()._load_model()
        self.model = ManipulationTask(
            mujoco_arena=_table_arena(self),
            mujoco_robots=[robot.robot_model for robot in self.robots],
        )

    def _reset_internal(self):
        super()._reset_internal()
        robot = self.robots[0]
        self.home_qpos = np.array(robot.init_qpos, dtype=float)
        idx = robot._ref_joint_pos_indexes
        table_top = self.table_offset[2]
        # The Robotiq 85's own links touch each other in every pose; only other contacts
        # (arm with table, arm with itself) make a start invalid.
        gripper_geoms = {
            self.sim.model.geom_name2id(n) for n in robot.gripper[robot.arms[0]].contact_geoms
        }
        # Rejection sampling keeps the start collision free; 200 draws are far more than
        # needed (about 1 in 3 draws is accepted at 0.3 rad) and bound the loop.
        for _ in range(200):
            q = self.home_qpos + np.random.uniform(-1.0, 1.0, self.home_qpos.size) * self.perturbation
            self.sim.data.qpos[idx] = q
            self.sim.data.qvel[robot._ref_joint_vel_indexes] = 0.0
            self.sim.forward()
            eef_z = self.sim.data.site_xpos[robot.eef_site_id[robot.arms[0]]][2]
            contacts = self.sim.data.contact[: self.sim.data.ncon]
            foreign = [c for c in contacts if not {c.geom1, c.geom2} <= gripper_geoms]
            if eef_z >= table_top + self.min_clearance and not foreign:
                break
        else:
            raise RuntimeError("no collision-free perturbed start in 200 draws; lower perturbation")
        robot.composite_controller.update_state()
        self.cycle_phase = 0
        self._update_cycle()

    def _update_cycle(self) -> None:
        width = fingerpad_distance(self)
        if self.cycle_phase in (0, 2) and width >= self.open_width:
            self.cycle_phase += 1
        elif self.cycle_phase == 1 and width <= self.closed_width:
            self.cycle_phase = 2

    def _post_action(self, action):
        reward, done, info = super()._post_action(action)
        self._update_cycle()
        return reward, done, info

    def joint_error(self) -> float:
        """Largest |q - q_home| (rad) over the arm joints, from the simulation state."""
        robot = self.robots[0]
        q = self.sim.data.qpos[robot._ref_joint_pos_indexes]
        return float(np.max(np.abs(q - self.home_qpos)))

    def _check_success(self):
        return bool(
            self.cycle_phase == 3
            and fingerpad_distance(self) >= self.open_width
            and self.joint_error() <= self.home_tolerance
        )


class Push(ManipulationEnv):
    """Push gesture: push a cube across the table into a goal region without grasping it.

    A cube (half-size ``cube_half_size``) is placed near the table centre with a random yaw; a
    goal point is drawn ``goal_distance`` m away from it in a direction within
    ``goal_angle`` rad of ``+y`` (across the table, in front of the robot). The goal is shown
    as a flat visual site (no collision).

    The environment checks robosuite's ``_check_grasp`` (both finger pads in contact with the
    cube) after every control step and latches ``grasped`` if it ever held. Success
    (:meth:`_check_success`) is: the cube's centre is within ``goal_tolerance`` m of the goal
    in the table plane, the cube rests on the table (not lifted), and it was never grasped.

    Parameters
    ----------
    robots : str
        A single-arm robot, e.g. ``"Kinova3"``.
    goal_tolerance : float
        Success radius (m) in the table plane.
    goal_distance : tuple of float
        (low, high) range of the cube-to-goal distance (m) at reset.
    goal_angle : tuple of float
        (low, high) range (rad) of the push direction, measured from the table's +x axis.
    cube_half_size : float
        Half the cube's edge (m).
    cube_x_range, cube_y_range : tuple of float
        Where the cube's centre is drawn, relative to the table centre (m).
    **kwargs
        Passed to robosuite's ``ManipulationEnv``.
    """

    def __init__(
        self,
        robots,
        *,
        goal_tolerance: float = 0.03,
        goal_distance=(0.10, 0.15),
        goal_angle=(np.pi / 4, 3 * np.pi / 4),
        cube_half_size: float = 0.025,
        cube_x_range=(-0.06, 0.0),
        cube_y_range=(-0.10, -0.05),
        table_full_size=_TABLE_FULL_SIZE,
        table_friction=_TABLE_FRICTION,
        use_camera_obs: bool = False,
        use_object_obs: bool = True,
        placement_initializer=None,
        initialization_noise="default",
        **kwargs,
    ):
        if not goal_tolerance > 0:
            raise ValueError(f"goal_tolerance must be > 0 m, got {goal_tolerance}")
        if not 0 <= goal_distance[0] <= goal_distance[1]:
            raise ValueError(f"goal_distance must be (low, high) with 0 <= low <= high, got {goal_distance}")
        self.goal_tolerance = float(goal_tolerance)
        self.goal_distance = tuple(float(v) for v in goal_distance)
        self.goal_angle = tuple(float(v) for v in goal_angle)
        self.cube_half_size = float(cube_half_size)
        self.cube_x_range = tuple(cube_x_range)
        self.cube_y_range = tuple(cube_y_range)
        _set_table(self, full_size=table_full_size, friction=table_friction)
        self.use_object_obs = use_object_obs
        self.placement_initializer = placement_initializer
        self.goal_pos = np.zeros(3)
        self.grasped = False
        # "default" noise on the start joints (robosuite: Gaussian, 0.02 rad), as Lift and Stack.
        super().__init__(
            robots=robots, use_camera_obs=use_camera_obs, initialization_noise=initialization_noise, **kwargs
        )

    def reward(self, action=None):
        """Sparse: 1 on success, else 0."""
        return float(self._check_success())

    def _load_model(self):
        super()._load_model()
        arena = _table_arena(self)
        material = CustomMaterial(
            texture="WoodBlue",
            tex_name="bluewood",
            mat_name="bluewood_mat",
            tex_attrib={"type": "cube"},
            mat_attrib={"texrepeat": "1 1", "specular": "0.4", "shininess": "0.1"},
        )
        h = self.cube_half_size
        self.cube = BoxObject(name="cube", size=[h, h, h], rgba=[0, 0, 1, 1], material=material)
        # A flat disc just above the table marks the goal; a site has no collision.
        arena.worldbody.append(
            new_site(
                name="push_goal",
                pos=(0.0, 0.0, self.table_offset[2] + 0.001),
                size=(self.goal_tolerance, 0.001),
                rgba=(0.0, 0.8, 0.0, 0.5),
                type="cylinder",
            )
        )
        if self.placement_initializer is not None:
            self.placement_initializer.reset()
            self.placement_initializer.add_objects(self.cube)
        else:
            self.placement_initializer = UniformRandomSampler(
                name="ObjectSampler",
                mujoco_objects=self.cube,
                x_range=list(self.cube_x_range),
                y_range=list(self.cube_y_range),
                rotation=None,
                ensure_object_boundary_in_range=False,
                ensure_valid_placement=True,
                reference_pos=self.table_offset,
                z_offset=0.002,
            )
        self.model = ManipulationTask(
            mujoco_arena=arena,
            mujoco_robots=[robot.robot_model for robot in self.robots],
            mujoco_objects=self.cube,
        )

    def _setup_references(self):
        super()._setup_references()
        self.cube_body_id = self.sim.model.body_name2id(self.cube.root_body)
        self.goal_site_id = self.sim.model.site_name2id("push_goal")

    def _setup_observables(self):
        observables = super()._setup_observables()
        if self.use_object_obs:

            @sensor(modality="object")
            def cube_pos(obs_cache):
                return np.array(self.sim.data.body_xpos[self.cube_body_id])

            @sensor(modality="object")
            def goal_pos(obs_cache):
                return np.array(self.goal_pos)

            for s in (cube_pos, goal_pos):
                observables[s.__name__] = Observable(
                    name=s.__name__, sensor=s, sampling_rate=self.control_freq
                )
        return observables

    def _reset_internal(self):
        super()._reset_internal()
        if not self.deterministic_reset:
            for obj_pos, obj_quat, obj in self.placement_initializer.sample().values():
                self.sim.data.set_joint_qpos(
                    obj.joints[0], np.concatenate([np.array(obj_pos), np.array(obj_quat)])
                )
            self.sim.forward()
            cube = self.sim.data.body_xpos[self.cube_body_id]
            dist = np.random.uniform(*self.goal_distance)
            angle = np.random.uniform(*self.goal_angle)
            self.goal_pos = np.array(
                [cube[0] + dist * np.cos(angle), cube[1] + dist * np.sin(angle), self.table_offset[2]]
            )
        self.sim.model.site_pos[self.goal_site_id][:2] = self.goal_pos[:2]
        self.grasped = False

    def _post_action(self, action):
        reward, done, info = super()._post_action(action)
        # Latch: one control step with both finger pads on the cube makes the episode a grasp.
        if self._check_grasp(gripper=self.robots[0].gripper, object_geoms=self.cube):
            self.grasped = True
        return reward, done, info

    def cube_goal_distance(self) -> float:
        """Distance (m) in the table plane between the cube's centre and the goal."""
        cube = self.sim.data.body_xpos[self.cube_body_id]
        return float(np.linalg.norm(cube[:2] - self.goal_pos[:2]))

    def cube_on_table(self) -> bool:
        """Whether the cube's centre is at resting height (within 1 cm) above the table top."""
        cube_z = self.sim.data.body_xpos[self.cube_body_id][2]
        return bool(cube_z < self.table_offset[2] + self.cube_half_size + 0.01)

    def _check_success(self):
        return bool(
            not self.grasped
            and self.cube_on_table()
            and self.cube_goal_distance() <= self.goal_tolerance
        )
