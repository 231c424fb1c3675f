# @package _global_
# Ablation: error of the object-pose estimate the robot skills act on (a camera pipeline's
# error; robot.perception in conf/robot/default.yaml). For `repro robot`, not `repro run`:
#   repro robot -m experiment=ablation_robot_noise
# 4 position-noise sds (0, 5, 10, 20 mm per axis) x pick, stack, push x 10 seeded episodes
# (seeds 0-9, the same scenes at every level). Wave is left out: it handles no object, so its
# episodes are the same at every level (robot.tasks=[wave,pick,stack,push] puts it back).
# Each job writes robot.json; at the end noise_curve.json
# (success rate per task and level, Wilson 95 % intervals, where each task collapses) goes
# into the sweep directory. More seeds: add seed=0,10,20 (disjoint blocks of 10).
experiment: ablation_robot_noise
robot:
  episodes: 10
  tasks: [pick, stack, push]
hydra:
  sweeper:
    params:
      robot.perception.position_sd: 0,0.005,0.01,0.02
  callbacks:
    robot_noise_curve:
      _target_: repro.app.robot_ablation.NoiseCurveCallback
      collapse_rate: 0.5
