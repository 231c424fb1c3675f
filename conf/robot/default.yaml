# Robot validation with robosuite's Kinova Gen3 ("Kinova3"); see docs/robot.md.
# `repro run robot.enabled=true` executes each recognised gesture's task; `repro robot` runs
# `episodes` seeded episodes of every task and writes robot.json. Every key and its default:
# RobotConfig (src/repro/config/robot.py), `repro describe robot`.
