"""The default of every :class:`~repro.model.classifier.GestureGMMClassifier` parameter, in one place.

The estimator's signature and the config schema (:class:`repro.config.ModelConfig`,
:class:`repro.config.VotingConfig`) both read them, so ``GestureGMMClassifier()`` and
``repro run`` fit the same model on the same table. This module imports nothing of scikit-learn
or scipy: the config schema reads it without loading the estimator.
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GMM_DEFAULTS", "GMMDefaults", "BACKEND_NAMES", "GRANULARITIES", "MAPPINGS", "VOTING_RULES"]

# The string options of the parameters whose code needs scipy or scikit-learn; the estimator's
# parameter constraints and the config's option enums are built from these.
BACKEND_NAMES = ("paper", "sklearn")
"""EM implementations (:data:`repro.model.starts.BACKENDS`)."""
GRANULARITIES = ("points", "videos")
"""What one mixture point is: a landmark of a video, or a whole video."""
MAPPINGS = ("hungarian", "majority")
"""How components become classes (:func:`repro.model.voting.map_components`)."""
VOTING_RULES = ("majority", "sum_log_prob")
"""How a video's voter decisions become one class (the classifier's ``voting``)."""


@dataclass(frozen=True)
class GMMDefaults:
    """One field per estimator parameter (the classifier's docstring says what each means)."""

    n_components: int | None = None  # None: the number of classes in y (the paper's K = tasks)
    backend: str = "paper"
    covariance_type: str = "full"
    reg_covar: float = 1e-6
    tol: float = 1e-3
    max_iter: int = 100
    n_init: int = 10  # EM starts, best likelihood kept (interpretation em_restarts: the paper runs EM once)
    init_params: str = "kmeans"
    random_state: int | None = None
    granularity: str = "points"
    mapping: str = "hungarian"
    voting: str = "majority"


GMM_DEFAULTS = GMMDefaults()
