"""The option lists of the features stage (:mod:`repro.features`), in a module that imports
nothing: the config schema builds its enums from them without loading scikit-learn."""
from __future__ import annotations

__all__ = ["FEATURE_KINDS", "NORMALISATIONS", "Z_REFERENCES"]

FEATURE_KINDS = ("variance", "std", "range", "velocity", "temporal")
NORMALISATIONS = ("zscore", "none", "log_zscore", "robust")
Z_REFERENCES = ("camera", "wrist")
