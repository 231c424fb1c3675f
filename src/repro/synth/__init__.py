"""Synthetic 21-landmark hand motion for the paper's four gestures."""
from repro.synth.generate import GeneratorConfig, SplitPlan, generate, generate_features, iter_chunks, plan_videos
from repro.synth.persons import PersonDistribution, Uniform
from repro.synth.sensor import SensorConfig

__all__ = [
    "GeneratorConfig", "SplitPlan", "PersonDistribution", "Uniform", "SensorConfig",
    "generate", "generate_features", "iter_chunks", "plan_videos",
]
