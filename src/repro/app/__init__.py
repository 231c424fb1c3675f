"""The application layer around the core: the ``repro`` command, sweeps and their jobs, MLflow
tracking, calibration, the sensitivity rerun, the reviewer report, the robot and video.

Everything outside ``repro.app`` is the core: arrays and small dataclasses, usable from a notebook
without Hydra, MLflow, robosuite, OpenCV, Jinja2 or matplotlib (``tests/test_architecture.py``
holds that rule). The core reaches into this package only for three optional stages a config
asks for: video data, the detection probe and the robot tasks.
"""
