"""Synthetic 21-landmark hand motion for the paper's four gestures.

The dataset's specification (:mod:`repro.synth.spec`, persons, sensor) is imported with the
package; the generator, which needs pandas, when one of its names is first used, so the config
schema that embeds the specification (``data.synth``) loads no table code.
"""
import sys
import types

from repro.synth.persons import PersonDistribution, Uniform
from repro.synth.sensor import SensorConfig
from repro.synth.spec import GeneratorConfig, SplitPlan

__all__ = [
    "GeneratorConfig", "SplitPlan", "PersonDistribution", "Uniform", "SensorConfig",
    "generate", "generate_features", "iter_chunks", "plan_videos",
]

_GENERATOR = ("generate", "generate_features", "iter_chunks", "plan_videos")


class _Package(types.ModuleType):
    # Python binds a package attribute to every submodule it loads; here ``repro.synth.generate``
    # names the generator function (the public API), so the submodule of that name may not
    # replace it.
    def __getattr__(self, name: str):
        if name in _GENERATOR:
            from repro.synth.generate import generate, generate_features, iter_chunks, plan_videos

            return {"generate": generate, "generate_features": generate_features,
                    "iter_chunks": iter_chunks, "plan_videos": plan_videos}[name]
        raise AttributeError(f"module 'repro.synth' has no attribute {name!r}")

    def __setattr__(self, name: str, value) -> None:
        if name != "generate" or not isinstance(value, types.ModuleType):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
