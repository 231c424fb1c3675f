"""Schemas of a run's stage groups: data, features, model, voting, metrics, baselines, notes,
evaluation, and how a run is recorded (tracking, cache, sweep)."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import List, Optional

from repro.config.budget import DEFAULT_MEMORY_GIB, DEFAULT_OPERATIONS
from repro.bounds import bounded, seed_field
from repro.config.options import (
    Backend, CovarianceType, DataSource, FeatureKind, Granularity, InitParams, Mapping, Normalisation,
    VotingRule, ZReference,
)
from repro.data.schema import DEFAULT_GESTURES, MAX_FRAME_RATIO, MAX_FRAMES
from repro.model.defaults import GMM_DEFAULTS
from repro.synth.spec import GeneratorConfig

__all__ = [
    "DataConfig", "FeatureConfig", "ModelConfig", "VotingConfig", "MetricsConfig", "BaselineConfig",
    "NotesConfig", "EvalMode", "EvalConfig", "TrackingConfig", "CacheConfig", "SweepConfig", "BudgetConfig",
]

DEFAULT_REPLICATE_KEYS: tuple[str, ...] = ("seed", "*.seed")
"""Override keys (fnmatch patterns) that repeat an experiment rather than change it: the seeds
(:func:`repro.evaluation.replicate_keys.is_replicate_key`)."""

MAX_WORKERS = 256
"""Most worker processes a stage may start (a process pool's size must fit a C int; no machine this
runs on has more cores)."""


# Option lists of plain-string fields, from the code that consumes the value (called only when a
# value is checked, so importing the schema loads no scikit-learn).
def silhouette_metrics() -> list[str]:
    """What ``sklearn.metrics.silhouette_score`` accepts without extra arguments (mahalanobis,
    seuclidean, wminkowski need a matrix or weights the config cannot give; haversine only takes
    2-d points)."""
    from sklearn.metrics.pairwise import _VALID_METRICS

    return sorted(set(_VALID_METRICS) - {"precomputed", "mahalanobis", "seuclidean", "wminkowski", "haversine"})


def svm_kernels() -> list[str]:
    """SVC's own constraint; "precomputed" needs a Gram matrix, not the feature vectors we pass."""
    from sklearn.svm import SVC
    from sklearn.utils._param_validation import StrOptions

    (options,) = [c.options for c in SVC._parameter_constraints["kernel"] if isinstance(c, StrOptions)]
    return sorted(set(options) - {"precomputed"})


def estimator_constraints() -> dict:
    """The estimator's own parameter rules, which are the model group's."""
    from repro.model.classifier import GestureGMMClassifier

    return GestureGMMClassifier._parameter_constraints


REFERENCE_MODELS: tuple[str, ...] = ("logistic_regression",)
"""Supervised references :func:`repro.evaluation.baselines.fit_reference` fits (``baseline.reference``)."""


def reference_models() -> list[str]:
    return list(REFERENCE_MODELS)


@dataclass
class DataConfig:
    """Where landmarks come from, and the rules every dataset must satisfy."""

    source: DataSource = DataSource.synthetic
    path: Optional[str] = None
    """Landmark table (.csv, .csv.gz, .parquet) for ``source=landmarks``; clip directory (or one
    sidecar / video file) for ``source=video``; a ``.pose`` file or a directory of them for
    ``source=pose``."""
    hand: str = "right"
    """``source=pose``: which hand's 21 landmarks to read (``right`` or ``left``)."""
    languages: Optional[List[str]] = None
    """``source=pose``: keep only clips of these sign languages (``index.csv``); null = all."""
    skip_missing_hand: bool = True
    """``source=pose``: drop clips in which the chosen hand is complete in fewer than
    ``min_valid_frames`` frames (e.g. Irish signers use the left hand) instead of failing."""
    gestures: List[str] = field(default_factory=lambda: list(DEFAULT_GESTURES))
    min_valid_frames: int = bounded(30, ge=1)
    """A video with fewer frames in which the hand was detected is rejected."""
    fps: float = bounded(30.0, gt=0)
    """Frame rate of imported tables (synthetic data uses ``synth.fps``)."""
    test_person_fraction: float = bounded(0.25, gt=0, lt=1)
    """Tables without a ``split`` column: the share of persons held out as ``test``."""
    synth: GeneratorConfig = field(default_factory=GeneratorConfig)
    workers: int = bounded(1, ge=1, le=MAX_WORKERS)
    """Processes generating synthetic chunks; the data do not depend on it."""
    realism_evidence: bool = False
    """Write ``realism.json`` (:mod:`repro.realism.evidence`): realism statistics of this
    generator, the uncalibrated one and the real lexicon (if fetched), for the report's "How
    real is the synthetic hand?" section. Set by the realism-calibrated preset."""
    calibrated_claims: List[str] = field(default_factory=list)
    """Ids of paper claims whose metric this data preset was tuned to match (``repro
    calibrate`` writes them into ``conf/data/paper_calibrated.yaml``). Their verdicts are
    labelled ``calibrated`` -- agreement by construction -- and every other claim
    ``out-of-sample``. Does not change the data."""
    calibration_seeds: List[int] = field(default_factory=list)
    """Seeds the calibration of this preset measured (``repro calibrate`` records them). A run
    on this preset refuses them: a seed the data were tuned on is no evidence
    (:func:`repro.run.replicates.replicate_seeds`)."""
    max_frames: int = bounded(MAX_FRAMES, ge=1)
    """Imported tables: a frame index at or above it is an error (the cap on a clip's length)."""
    max_frame_ratio: float = bounded(MAX_FRAME_RATIO, ge=1.0)
    """Imported tables: how sparse frame indices may be (:data:`repro.data.schema.MAX_FRAME_RATIO`)."""


@dataclass
class FeatureConfig:
    """Per-landmark features of a clip and their normalisation (paper: variance, z-score)."""

    kind: FeatureKind = FeatureKind.variance
    normalise: Normalisation = Normalisation.zscore
    z_reference: ZReference = ZReference.camera
    min_valid_frames: int = bounded(2, ge=1)
    """A landmark seen in fewer frames of a video is an error naming the video."""
    temporal_segments: int = bounded(3, ge=1)
    """Segments of the ``temporal`` feature (mean displacement from the first frame per segment)."""


@dataclass
class ModelConfig:
    """Gaussian mixture fitted with EM; K defaults to the number of gestures.

    Field names are :class:`~repro.model.classifier.GestureGMMClassifier`'s parameter names,
    so the pipeline passes them through unchanged; their defaults are the estimator's own
    (:data:`repro.model.defaults.GMM_DEFAULTS`), and so are their rules (its parameter constraints).
    """

    _parameter_constraints = staticmethod(estimator_constraints)  # not a field: no annotation

    backend: Backend = Backend(GMM_DEFAULTS.backend)
    n_components: Optional[int] = GMM_DEFAULTS.n_components
    covariance_type: CovarianceType = CovarianceType(GMM_DEFAULTS.covariance_type)
    reg_covar: float = GMM_DEFAULTS.reg_covar
    tol: float = GMM_DEFAULTS.tol
    max_iter: int = GMM_DEFAULTS.max_iter
    n_init: int = GMM_DEFAULTS.n_init
    """EM starts; the best likelihood is kept (interpretation ``em_restarts``: the paper runs EM once)."""
    init_params: InitParams = InitParams(GMM_DEFAULTS.init_params)
    granularity: Granularity = Granularity(GMM_DEFAULTS.granularity)
    mapping: Mapping = Mapping(GMM_DEFAULTS.mapping)
    random_state: Optional[int] = GMM_DEFAULTS.random_state
    """Seed of EM's initialisation; ``None``: the run's ``seed``."""


@dataclass
class VotingConfig:
    """How a video's 21 landmark decisions become one gesture (paper: majority, Table II)."""

    rule: VotingRule = VotingRule(GMM_DEFAULTS.voting)


@dataclass
class MetricsConfig:
    silhouette_metric: str = bounded("euclidean", options=silhouette_metrics)
    timing_repeats: int = bounded(5, ge=1)
    """Repetitions of the recognition-time measurement (the fastest is reported)."""
    table2_videos: int = bounded(4, ge=1)
    """Test videos whose per-landmark responsibilities are kept (the paper's Table II)."""
    people_silhouette: bool = False
    """Also compute silhouettes on the people split (O(n^2): 4200 points cost ~1 s)."""


@dataclass
class BaselineConfig:
    """The paper's Silhouette baseline (Maharani et al. 2018: K-means + SVM) and a supervised
    reference on the same features."""

    enabled: bool = True
    svm_kernel: str = bounded("rbf", options=svm_kernels)
    svm_c: float = bounded(1.0, gt=0)
    reference: str = bounded("logistic_regression", options=reference_models)
    seed: Optional[int] = seed_field(None)
    """Seed of K-means and the reference model; ``None``: the run's ``seed``."""


@dataclass
class NotesConfig:
    """Reviewer notes computed by the run for the report (:mod:`repro.evaluation.notes`)."""

    enabled: bool = True
    splits: List[str] = field(default_factory=lambda: ["test", "people"])
    """Held-out splits whose clips are time-reversed for the time-order note."""


class EvalMode(Enum):
    holdout = "holdout"
    """The paper's protocol: fit on ``train``, report ``test`` and ``people``."""
    lopo = "lopo"
    """Additionally, leave-one-person-out cross-validation over the persons of ``eval.splits``."""


@dataclass
class EvalConfig:
    """How generalisation is estimated (the hold-out metrics are always computed)."""

    mode: EvalMode = EvalMode.holdout
    splits: List[str] = field(default_factory=lambda: ["train", "test"])
    """Splits whose persons form the leave-one-person-out pool (``mode=lopo``)."""
    n_seeds: int = bounded(1, ge=1)
    """Replicates of the whole protocol in one run: seeds ``seed .. seed + n_seeds - 1``, each
    with its own data, model and baselines; claims are judged over their distribution
    (:mod:`repro.run.replicates`). The first seed is the headline run whose files are written."""
    workers: int = bounded(2, ge=1, le=MAX_WORKERS)
    """Processes computing the replicate seeds (results do not depend on it)."""


@dataclass
class TrackingConfig:
    """MLflow tracking of ``repro run`` (``tracking=mlflow``, ``tracking=none``)."""

    enabled: bool = True
    uri: Optional[str] = None
    """Tracking URI; ``None``: ``$MLFLOW_TRACKING_URI`` or ``sqlite:///<project>/mlruns.db``."""
    experiment_name: str = "repro"
    run_name: Optional[str] = None
    """Readable prefix of the run name; ``None``: built from the overrides. A unique suffix
    is always appended."""
    log_artifacts: bool = True
    """Upload the run directory's files (config, results, features, claims, model, figures)."""
    sqlite_wal: bool = True
    """SQLite stores: WAL journal + ``synchronous=NORMAL`` (10x cheaper commits, readers do
    not block writers). Set false when the database is on a network file system."""
    retry_budget_s: float = 30.0
    """Total seconds a finished run may spend logging itself to MLflow, retries with bounded
    exponential back-off included (0: one attempt, waited for at most ``request_timeout_s``). When it runs out the run still ends ``ok``:
    ``job.json`` says ``"tracking": {"status": "pending"}`` and ``repro log DIR`` logs it later."""
    request_timeout_s: float = 10.0
    """Seconds one HTTP request to a tracking server may take (``$MLFLOW_HTTP_REQUEST_TIMEOUT``
    wins when set): a server that accepts but never answers costs one such wait per attempt."""


@dataclass
class CacheConfig:
    """Content-hash cache of stage outputs (dataset, features, fitted model, evaluation)."""

    enabled: bool = True
    dir: Optional[str] = None
    """Cache root; ``None``: ``$REPRO_CACHE_DIR`` or ``<project>/.cache/repro``."""
    verify: bool = True
    """Check every file of an entry against its recorded sha256 before using it."""


@dataclass
class SweepConfig:
    """Multirun behaviour (``repro run -m``)."""

    resume: bool = True
    """Skip a job whose complete results already exist for the same run key (config hash +
    code version); failed and missing jobs run again."""
    replicate_keys: List[str] = field(default_factory=lambda: list(DEFAULT_REPLICATE_KEYS))
    """Override keys (fnmatch patterns) that repeat an experiment rather than change it:
    aggregate.csv and the report take means and intervals over them and group by the rest
    (``sweep.replicate_keys=[seed,data.path]`` for a set of recordings)."""
    name: Optional[str] = None
    """Sweep directory ``multirun/<name>``; null: ``multirun/<experiment>-<digest of the sweep's
    overrides>``, so rerunning the same command resumes in the same directory
    (``hydra.sweep.dir=DIR`` overrides both)."""


@dataclass
class BudgetConfig:
    """What a run may cost, checked against its estimate before any work (:mod:`repro.config.budget`)."""

    memory_gib: float = bounded(DEFAULT_MEMORY_GIB, gt=0)
    """Estimated peak memory of the landmark data (GiB); raise it on a larger machine."""
    operations: float = bounded(DEFAULT_OPERATIONS, gt=0)
    """Estimated landmark operations (frames x landmarks generated, featurised or fitted)."""
