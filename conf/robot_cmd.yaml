# `repro robot`: `robot.episodes` seeded episodes of every task of robot.tasks with robosuite's
# Kinova3; writes robot.json (success rate per task with Wilson 95% interval, mean steps and
# seconds per episode) to the run directory and prints a success table. Schema:
# RobotCommandConfig in src/repro/config/commands.py. Example: repro robot robot.episodes=5 seed=100
defaults:
  - base_robot_cmd
  - hydra: default   # run/sweep directories (conf/hydra/default.yaml)
  - robot: default
  - tracking: mlflow
  - optional experiment: null   # e.g. experiment=ablation_robot_noise (with -m)
  - _self_

hydra:
  job:
    name: robot
