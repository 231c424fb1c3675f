"""repro: a reproduction harness for 'Dynamic Hand Gesture Recognition for Robot Manipulator Tasks'.

The core library (data, synth, features, model, metrics, baselines, claims) takes numpy arrays
and small dataclasses and knows nothing of Hydra or MLflow::

    from repro import GestureGMMClassifier, VarianceFeatures
"""
from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "GestureGMMClassifier", "VarianceFeatures", "PointNormaliser"]


def __getattr__(name: str):
    # Lazy: `import repro` (and `repro --help`) must not pay for scikit-learn.
    if name == "GestureGMMClassifier":
        from repro.model.classifier import GestureGMMClassifier

        return GestureGMMClassifier
    if name in ("VarianceFeatures", "PointNormaliser"):
        from repro import features

        return getattr(features, name)
    raise AttributeError(f"module 'repro' has no attribute {name!r}")
