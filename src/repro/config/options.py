"""Config enums built from the option lists the stages define (one list, written once).

Member names equal their values, so what a config records (``k-means++``) is what a user types
back as an override. The lists live with the stages that use them, in modules that import
nothing heavy (:mod:`repro.feature_options`, :mod:`repro.data.schema`, :mod:`repro.model.defaults`,
:mod:`repro.model.em`; the estimator's parameter constraints are built from the same lists); this
module only turns them into the ``Enum`` types Hydra checks at compose time.
"""
from __future__ import annotations

from enum import Enum
from typing import Iterable

from repro.data.schema import DATA_SOURCES
from repro.feature_options import FEATURE_KINDS, NORMALISATIONS, Z_REFERENCES
from repro.model.defaults import BACKEND_NAMES, GRANULARITIES, MAPPINGS, VOTING_RULES
from repro.model.em import COVARIANCE_TYPES, INIT_PARAMS

__all__ = [
    "DataSource", "FeatureKind", "Normalisation", "ZReference", "Backend", "CovarianceType",
    "InitParams", "Granularity", "Mapping", "VotingRule",
]


def _options(name: str, values: Iterable[str], doc: str) -> type[Enum]:
    """A config Enum built from the option list its stage defines, with member names equal to
    their values: what a config records (``k-means++``) is what a user types back."""
    options = Enum(name, [(v, v) for v in values], module=__name__, qualname=name)
    options.__doc__ = doc
    return options


DataSource = _options(
    "DataSource", DATA_SOURCES,
    "Where landmarks come from: synthetic generator, landmark table (data.path = file), RGB-D clips "
    "(data.path = clip directory, through video.backend) or .pose files (data.path = file or directory).")


FeatureKind = _options("FeatureKind", FEATURE_KINDS, "Per-landmark clip feature (repro.features).")
Normalisation = _options("Normalisation", NORMALISATIONS, "Normaliser of the feature points.")
ZReference = _options(
    "ZReference", Z_REFERENCES,
    "camera: z is the depth in the camera frame (what an RGB-D camera gives); wrist: z relative to "
    "the wrist, as MediaPipe reports it (hides motion along the optical axis).")
Backend = _options("Backend", sorted(BACKEND_NAMES), "EM implementation: the paper's (numpy) or scikit-learn's.")
CovarianceType = _options("CovarianceType", COVARIANCE_TYPES, "Covariance structure of the mixture's components.")
InitParams = _options("InitParams", sorted(INIT_PARAMS), "How EM's starting parameters are drawn.")
Granularity = _options(
    "Granularity", sorted(GRANULARITIES),
    "points: every landmark of every video is one point (the paper: 80 x 21 = 1680 points); "
    "videos: one 21*d-dimensional vector per video.")
Mapping = _options("Mapping", sorted(MAPPINGS), "How components become gestures (training labels).")
VotingRule = _options("VotingRule", sorted(VOTING_RULES), "How a video's landmark decisions become one gesture.")

