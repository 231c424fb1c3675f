"""Robot validation of the paper's gesture -> task chain with robosuite's Kinova Gen3 ("Kinova3").

The only package of repro that imports robosuite. Importing it imports robosuite (about 0.5 s;
a missing or broken install raises :class:`repro.errors.OptionalDependencyError` naming the
install command) and registers this project's environments, so afterwards
``robosuite.make("Push", robots="Kinova3")`` and ``robosuite.make("GripperInit", ...)`` work.
``import repro`` alone never loads it.

Modules
-------
envs        ``GripperInit`` (wave) and ``Push`` environments
servo       the end-effector servo (OSC actions, step budget), object-pose estimate, grasp yaw
skills      scripted closed-loop skills for the four tasks, driving the servo
tasks       gesture -> task table, environment construction, one seeded episode
validation  ``execute_predictions`` (recognised gestures -> task success) and ``run_benchmark``
recognised  ``execute_recognised``: the default reproduction's budgeted stage, its cache content
frames      offscreen frames for reports: start/end PNGs and per-task ``filmstrips``
ablation    success rate vs perception error (``noise_curve``, ``experiment=ablation_robot_noise``)
latency     end of a clip -> first command to the arm (``command_latency``)

See docs/robot.md for the tasks, success tests and measured numbers.
"""
from __future__ import annotations

from repro.robot._deps import require_robosuite

require_robosuite()

from repro.robot import envs  # noqa: E402,F401  (registers GripperInit and Push with robosuite)
