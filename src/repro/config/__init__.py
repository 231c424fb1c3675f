"""Structured-config schemas of every config group, registered in Hydra's ConfigStore.

The dataclasses here are the schema: ``conf/<group>/*.yaml`` files are merged into them, so a
misspelt key, a wrong type or an unknown choice (the ``Enum`` fields) fails when the config is
composed, with Hydra's own message, before any work starts. Ranges and string options that a
type cannot express are checked right after composition by :mod:`repro.validation` (one table).

This module imports no Hydra at import time: the pipeline can build these dataclasses directly
(``OmegaConf.to_object`` turns a composed config back into them). :func:`register` does the
ConfigStore work for the command-line shell.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Dict, Iterable, List, Optional

from sklearn.utils._param_validation import StrOptions

from repro import paths
from repro.claims import DEFAULT_MIN_REPLICATES
from repro.data.lexicon import lexicon_dir
from repro.data.schema import DATA_SOURCES, DEFAULT_GESTURES, MAX_FRAME_RATIO, MAX_FRAMES
from repro.features import FEATURE_KINDS, NORMALISATIONS, Z_REFERENCES
from repro.model.classifier import GestureGMMClassifier
from repro.model.em import COVARIANCE_TYPES
from repro.realism_calibration import SEARCH_SEED
from repro.stats import DEFAULT_REPLICATE_KEYS
from repro.synth.generate import GeneratorConfig
from repro.config.video import VideoConfig

__all__ = [
    "DataSource", "FeatureKind", "Normalisation", "ZReference", "Backend", "CovarianceType",
    "InitParams", "Granularity", "Mapping", "VotingRule", "ClaimRule", "EvidenceClass", "InterpretationSpec",
    "DataConfig", "FeatureConfig", "ModelConfig", "VotingConfig", "MetricsConfig",
    "BaselineConfig", "NotesConfig", "ClaimSpec", "PaperConfig", "GenerateConfig", "RunConfig", "RenderCommandConfig",
    "ExtractConfig", "VideoConfig", "RobotStepBudgets", "SkillConfig", "PerceptionConfig", "RobotConfig", "RobotCommandConfig",
    "register",
    "EvalMode", "EvalConfig", "TrackingConfig", "CacheConfig", "SweepConfig", "CalibrationSettings",
    "CalibrationTarget", "RealismCalibrationSettings", "CalibrateConfig", "register_resolvers", "RUN_KEY_EXCLUDE",
]


def _options(name: str, values: Iterable[str], doc: str) -> type[Enum]:
    """A config Enum built from the option list its stage defines, with member names equal to
    their values: what a config records (``k-means++``) is what a user types back."""
    options = Enum(name, [(v, v) for v in values], module=__name__, qualname=name)
    options.__doc__ = doc
    return options


def _estimator_options(param: str) -> list[str]:
    """The string options :class:`GestureGMMClassifier` accepts for ``param`` (its own list)."""
    (constraint,) = [c for c in GestureGMMClassifier._parameter_constraints[param] if isinstance(c, StrOptions)]
    return sorted(constraint.options)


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
Backend = _options("Backend", _estimator_options("backend"), "EM implementation: the paper's (numpy) or scikit-learn's.")
CovarianceType = _options("CovarianceType", COVARIANCE_TYPES, "Covariance structure of the mixture's components.")
InitParams = _options("InitParams", _estimator_options("init_params"), "How EM's starting parameters are drawn.")
Granularity = _options(
    "Granularity", _estimator_options("granularity"),
    "points: every landmark of every video is one point (the paper: 80 x 21 = 1680 points); "
    "videos: one 21*d-dimensional vector per video.")
Mapping = _options("Mapping", _estimator_options("mapping"), "How components become gestures (training labels).")
VotingRule = _options("VotingRule", _estimator_options("voting"), "How a video's landmark decisions become one gesture.")


class ClaimRule(Enum):
    """How a claim is judged over replicates (the texts: ``repro.claims.RULE_DOCS``)."""

    within = "within"
    """95 % CI of the replicate mean inside paper +/- tolerance (equivalence)."""
    greater = "greater"
    """Paired differences metric - compare_to: CI above 0, below 0, or no detectable difference."""
    proportion = "proportion"
    """The paper's count (48 of 50) against the pooled reproduction: predictive interval + Fisher."""
    at_most = "at_most"
    at_least = "at_least"
    equals = "equals"
    all_true = "all_true"
    """A property holding in every replicate (EM converges)."""
    rate_at_least = "rate_at_least"
    """A pooled success rate whose trials are the replicates (robot episodes), by its Wilson interval."""
    dominant_axes = "dominant_axes"
    """A gesture's variance lies mostly along the named axes (Figs. 4 and 6)."""
    realtime_budget = "realtime_budget"
    """The paper's own arithmetic: s/frame x frames against the clip's duration."""


class EvidenceClass(Enum):
    """What agreement with a claim is worth (the texts: ``repro.claims.CLASS_DOCS``)."""

    measured = "measured"
    by_construction = "by construction"
    calibrated = "calibrated"
    not_comparable = "not comparable"
    paper_inconsistency = "paper inconsistency"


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
    min_valid_frames: int = 30
    """A video with fewer frames in which the hand was detected is rejected."""
    fps: float = 30.0
    """Frame rate of imported tables (synthetic data uses ``synth.fps``)."""
    test_person_fraction: float = 0.25
    """Tables without a ``split`` column: the share of persons held out as ``test``."""
    synth: GeneratorConfig = field(default_factory=GeneratorConfig)
    workers: int = 1
    """Processes generating synthetic chunks; the data do not depend on it."""
    realism_evidence: bool = False
    """Write ``realism.json`` (:mod:`repro.realism_evidence`): realism statistics of this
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
    (:func:`repro.replicates.replicate_seeds`)."""
    max_frames: int = MAX_FRAMES
    """Imported tables: a frame index at or above it is an error (the cap on a clip's length)."""
    max_frame_ratio: float = MAX_FRAME_RATIO
    """Imported tables: how sparse frame indices may be (:data:`repro.data.schema.MAX_FRAME_RATIO`)."""


@dataclass
class FeatureConfig:
    """Per-landmark features of a clip and their normalisation (paper: variance, z-score)."""

    kind: FeatureKind = FeatureKind.variance
    normalise: Normalisation = Normalisation.zscore
    z_reference: ZReference = ZReference.camera
    min_valid_frames: int = 2
    """A landmark seen in fewer frames of a video is an error naming the video."""
    temporal_segments: int = 3
    """Segments of the ``temporal`` feature (mean displacement from the first frame per segment)."""


@dataclass
class ModelConfig:
    """Gaussian mixture fitted with EM; K defaults to the number of gestures.

    Field names are :class:`~repro.model.classifier.GestureGMMClassifier`'s parameter names,
    so the pipeline passes them through unchanged.
    """

    backend: Backend = Backend.paper
    n_components: Optional[int] = None
    covariance_type: CovarianceType = CovarianceType.full
    reg_covar: float = 1e-6
    tol: float = 1e-3
    max_iter: int = 100
    n_init: int = 10
    """EM starts; the best likelihood is kept (interpretation ``em_restarts``: the paper runs EM once)."""
    init_params: InitParams = InitParams.kmeans
    granularity: Granularity = Granularity.points
    mapping: Mapping = Mapping.hungarian
    random_state: Optional[int] = None
    """Seed of EM's initialisation; ``None``: the run's ``seed``."""


@dataclass
class VotingConfig:
    """How a video's 21 landmark decisions become one gesture (paper: majority, Table II)."""

    rule: VotingRule = VotingRule.majority


@dataclass
class MetricsConfig:
    silhouette_metric: str = "euclidean"
    timing_repeats: int = 5
    """Repetitions of the recognition-time measurement (the fastest is reported)."""
    table2_videos: int = 4
    """Test videos whose per-landmark responsibilities are kept (the paper's Table II)."""
    people_silhouette: bool = False
    """Also compute silhouettes on the people split (O(n^2): 4200 points cost ~1 s)."""


@dataclass
class BaselineConfig:
    """The paper's Silhouette baseline (Maharani et al. 2018: K-means + SVM) and a supervised
    reference on the same features."""

    enabled: bool = True
    svm_kernel: str = "rbf"
    svm_c: float = 1.0
    reference: str = "logistic_regression"
    seed: Optional[int] = None
    """Seed of K-means and the reference model; ``None``: the run's ``seed``."""


@dataclass
class NotesConfig:
    """Reviewer notes computed by the run for the report (:mod:`repro.notes`)."""

    enabled: bool = True
    splits: List[str] = field(default_factory=lambda: ["test", "people"])
    """Held-out splits whose clips are time-reversed for the time-order note."""


@dataclass
class ClaimSpec:
    """One number or statement of the paper and how a reproduction is judged against it."""

    id: str = "?"
    statement: str = ""
    source: str = ""
    """Where the paper says it (table, section)."""
    metric: str = ""
    """Key in results.json ``metrics`` (for ``dominant_axes``: the prefix of
    ``<metric>_<gesture>_<axis>``)."""
    rule: ClaimRule = ClaimRule.within
    evidence: EvidenceClass = EvidenceClass.measured
    evidence_by_source: Optional[Dict[str, EvidenceClass]] = None
    """Class per ``data.source`` when it depends on the data (axis claims: by construction on
    synthetic data, measured on imported or real data)."""
    paper_value: Optional[float] = None
    tolerance: float = 0.0
    compare_to: Optional[str] = None
    paper_interval: Optional[List[float]] = None
    paper_successes: Optional[int] = None
    paper_trials: Optional[int] = None
    successes_metric: Optional[str] = None
    trials_metric: Optional[str] = None
    """``proportion``: the paper's k of n and the metrics giving each replicate's k and n."""
    gesture: Optional[str] = None
    axes: List[str] = field(default_factory=list)
    among: List[str] = field(default_factory=lambda: ["x", "y", "z"])
    """``dominant_axes``: the gesture, its dominant axes and the axes compared."""
    paper_numbers: Dict[str, float] = field(default_factory=dict)
    """``realtime_budget``: seconds_per_frame, frames, clip_seconds as the paper states them."""
    min_replicates: Optional[int] = None
    """Replicates needed to decide this (measured) claim; ``None``: ``paper.min_replicates``."""
    interpretations: List[str] = field(default_factory=list)
    """Ids in ``paper.interpretations`` this claim's verdict depends on."""
    note: str = ""


@dataclass
class InterpretationSpec:
    """A reading this project makes where the paper is silent or unclear."""

    id: str = "?"
    topic: str = ""
    paper_says: str = ""
    """Quote or paraphrase of the paper."""
    source: str = ""
    our_reading: str = ""
    alternative: str = ""
    ablation: Optional[str] = None
    """``conf/experiment/<ablation>.yaml`` that measures the sensitivity; ``None``: none can."""
    alternative_overrides: List[str] = field(default_factory=list)
    """Overrides that switch the run to the alternative reading (empty: not expressible here).
    ``python -m repro.app.sensitivity RUN_DIR`` reruns the run's protocol under each and records how
    the verdicts move (``sensitivity.json``); measured numbers never live in the config."""


@dataclass
class PaperConfig:
    claims: List[ClaimSpec] = field(default_factory=list)
    interpretations: List[InterpretationSpec] = field(default_factory=list)
    min_replicates: int = DEFAULT_MIN_REPLICATES
    """Fewest replicates that decide a measured claim (below: ``inconclusive``)."""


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
    n_seeds: int = 1
    """Replicates of the whole protocol in one run: seeds ``seed .. seed + n_seeds - 1``, each
    with its own data, model and baselines; claims are judged over their distribution
    (:mod:`repro.replicates`). The first seed is the headline run whose files are written."""
    workers: int = 2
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
class RobotStepBudgets:
    """Control steps (at ``control_freq``) each task's skill may take before it is stopped.

    About three times the mean and at least 1.8 times the largest number of steps the skills took
    in 120 measured seeds per task (docs/robot.md), so a budget ends a stuck episode, not a slow one.
    """

    wave: int = 250
    pick: int = 350
    stack: int = 600
    push: int = 600


@dataclass
class SkillConfig:
    """Gains and margins of the scripted skills (units: m, rad, control steps).

    The operational-space controller takes delta actions in [-1, 1]: ±1 moves the position
    goal ±0.05 m and the orientation goal ±0.5 rad from the current pose.
    """

    gain_pos: float = 10.0
    """Position action per metre of error (saturates at ±1, i.e. 0.05 m per step)."""
    gain_ori: float = 2.0
    """Orientation action per radian of error."""
    reach_tol: float = 0.01
    """Distance (m) at which a free-space waypoint counts as reached."""
    fine_tol: float = 0.005
    """Distance (m) at which a contact waypoint (grasp, place, push start) counts as reached."""
    grip_steps: int = 15
    """Steps a gripper command is held before moving on (the Robotiq 85 closes in about 10)."""
    hover: float = 0.10
    """Height (m) above an object at which the gripper approaches and leaves it."""
    push_speed: float = 0.03
    """How far (m) ahead of the pusher each push target lies; the OSC force grows with it."""
    push_stop: float = 0.008
    """Cube-to-goal distance (m) at which pushing stops."""


@dataclass
class PerceptionConfig:
    """Error of the object-pose estimate the skills act on (a camera-based pipeline's error).

    The skills never read an object's true pose: they read the true pose plus an error drawn
    once per object and episode (a fixed bias for the whole episode, as a miscalibrated or
    biased camera estimate would give; a per-step white noise would be averaged away by the
    closed loop). The error is drawn from its own generator seeded by the episode seed, not
    from numpy's global RNG, so the scene of a seed is the same at every noise level and only
    the estimate differs (docs/robot.md).
    """

    position_sd: float = 0.0
    """Standard deviation (m) of the Gaussian position error, per axis (x, y, z)."""
    yaw_sd_deg: float = 0.0
    """Standard deviation (degrees) of the Gaussian error of the object's yaw (about world z)."""


@dataclass
class RobotConfig:
    """Robot validation in simulation (robosuite's Kinova Gen3, ``Kinova3``): each gesture's task.

    ``enabled`` switches the end-to-end stage of ``repro run`` (recognised gesture -> task
    episode -> success of the intended task); ``repro robot`` ignores it and always runs.
    """

    enabled: bool = False
    tasks: List[str] = field(default_factory=lambda: list(DEFAULT_GESTURES))
    """Tasks ``repro robot`` runs (gesture names)."""
    episodes: int = 20
    """Seeded episodes per task in ``repro robot`` (seeds ``seed .. seed + episodes - 1``)."""
    control_freq: int = 20
    """Control steps per simulated second (robosuite's default)."""
    hard_reset: bool = True
    """Rebuild the model at every reset (robosuite's default). With False, object sizes drawn
    when the environment was built are reused, so an episode's outcome would depend on the
    episodes before it."""
    max_steps: RobotStepBudgets = field(default_factory=RobotStepBudgets)
    skill: SkillConfig = field(default_factory=SkillConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    """Error of the object-pose estimate the skills use (default 0: the simulator's pose)."""
    wave_perturbation: float = 0.3
    """Half-width (rad) of the uniform offset added to every arm joint at the start of wave."""
    home_tolerance: float = 0.05
    """Wave success: largest |q - q_home| (rad) of any arm joint at the end."""
    gripper_open_width: float = 0.10
    """Finger-pad distance (m) at or above which the gripper is measured open (fully open 0.110)."""
    gripper_closed_width: float = 0.03
    """Finger-pad distance (m) at or below which it is measured closed (closed on nothing 0.015)."""
    push_goal_tolerance: float = 0.03
    """Push success: cube centre within this distance (m) of the goal in the table plane."""
    push_goal_distance: List[float] = field(default_factory=lambda: [0.10, 0.15])
    """(low, high) cube-to-goal distance (m) drawn at reset."""
    target_success_rate: float = 0.95
    """Success rate each task must reach in ``repro robot`` (the table marks it)."""
    frames: bool = False
    """``repro robot``: also render start/end PNG frames of each task's first episode into
    ``frames/`` of the run directory (headless OpenGL; works with EGL here, see docs/robot.md)."""
    frame_camera: str = "frontview"
    frame_width: int = 480
    frame_height: int = 360
    per_task: int = 2
    """End-to-end stage of the default reproduction (:func:`repro.app.robot.recognised.execute_recognised`):
    recognised test clips executed per true gesture (2 x 4 tasks: 21.7 s measured on 2 busy cores with
    robosuite's numba kernels already compiled, docs/robot.md)."""
    filmstrips: bool = True
    """End-to-end stage: also render one filmstrip per task (offscreen, :func:`repro.app.robot.frames.filmstrips`)
    for the report's "Robot execution" section."""


@dataclass
class OutputConfig:
    table_format: str = "csv.gz"
    """Landmark table format written by ``repro generate``: csv, csv.gz or parquet."""


@dataclass
class GenerateConfig:
    """``repro generate``: synthetic data to a landmark table + manifest."""

    seed: int = 0
    data: DataConfig = field(default_factory=DataConfig)
    output: OutputConfig = field(default_factory=OutputConfig)


@dataclass
class RunConfig:
    """``repro run``: the paper's recognition experiment."""

    seed: int = 0
    data: DataConfig = field(default_factory=DataConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    voting: VotingConfig = field(default_factory=VotingConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    baseline: BaselineConfig = field(default_factory=BaselineConfig)
    paper: PaperConfig = field(default_factory=PaperConfig)
    notes: NotesConfig = field(default_factory=NotesConfig)
    video: VideoConfig = field(default_factory=VideoConfig)
    """Used when ``data.source=video``."""
    robot: RobotConfig = field(default_factory=RobotConfig)
    """``robot.enabled=true``: execute each recognised test/people video's task in simulation."""
    experiment: Optional[str] = None
    """Name of the experiment preset (set by conf/experiment/*.yaml)."""
    eval: EvalConfig = field(default_factory=EvalConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    cache: CacheConfig = field(default_factory=CacheConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)

    def __post_init__(self) -> None:
        # The one place stage seeds are linked to the run seed: None means "the run's seed",
        # so RunConfig(seed=3) fits with seed 3 whether it was composed by Hydra or built here.
        if self.model.random_state is None:
            self.model = replace(self.model, random_state=self.seed)
        if self.baseline.seed is None:
            self.baseline = replace(self.baseline, seed=self.seed)


RUN_KEY_EXCLUDE = ("tracking", "cache", "sweep")
"""Sections of :class:`RunConfig` that change how a run is recorded, not what it computes;
they are left out of the run key (the config hash that resume and the cache match on)."""


@dataclass
class CalibrationSettings:
    """What ``repro calibrate`` searches for (see :mod:`repro.app.calibrate`)."""

    target: Optional[float] = None
    """Mean training silhouette to reach; ``None``: the paper's value of the first of
    ``calibrated_claims`` (Table III's GMM score, from conf/paper/claims.yaml)."""
    tolerance: float = 0.01
    seeds: List[int] = field(default_factory=lambda: list(range(8)))
    """Seeds the mean silhouette is taken over (common to every candidate, so candidates
    differ by the knob only)."""
    difficulty_grid: List[float] = field(default_factory=lambda: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0])
    """Where the response of the silhouette to ``data.synth.difficulty`` is measured first."""
    variability_bounds: List[float] = field(default_factory=lambda: [0.0, 1.0])
    """Search interval of the person-variability scale (1 = the generator's defaults), used
    when difficulty alone cannot reach the target."""
    max_evals: int = 20
    """Bisection steps at most (each is one pipeline fit per seed)."""
    output: Optional[str] = None
    """Where ``install=true`` puts the preset; ``None``: ``<conf>/data/paper_calibrated.yaml``."""
    install: bool = False
    """Also install the preset into ``conf/`` (a committed file); by default it is written to the
    run directory only (``paper_calibrated.yaml`` beside ``calibration.json``)."""
    calibrated_claims: List[str] = field(
        default_factory=lambda: ["table3_silhouette_proposed", "table3_silhouette_baseline"]
    )
    """Claims the preset marks ``calibrated`` (Table III: measured on the data that was tuned)."""


class CalibrationTarget(Enum):
    """What ``repro calibrate`` tunes the generator to."""

    table3 = "table3"
    """Table III's training silhouette (``calibrate.*``; writes conf/data/paper_calibrated.yaml)."""
    realism = "realism"
    """Real hands' realism statistics (``realism.*``; never a silhouette or an accuracy)."""


@dataclass
class RealismCalibrationSettings:
    """``repro calibrate target=realism`` (:func:`repro.app.calibrate_realism.calibrate_to_realism`)."""

    lexicon: Optional[str] = None
    """Directory of real ``.pose`` clips with ``index.csv``; ``None``: the fetched lexicon
    (``make real-hands``)."""
    hand: str = "right"
    seed: int = SEARCH_SEED
    """Search seed (>= 100000: disjoint from the reported seeds 0-99); checked on seed + 1."""
    videos_per_gesture: int = 20
    """Synthetic clips per view-matched gesture for each candidate."""
    rounds: int = 2
    """Passes of the coordinate search over the knobs."""
    install: bool = False
    """Also install the preset as ``conf/data/realistic.yaml`` (else only the run directory)."""


@dataclass
class CalibrateConfig(RunConfig):
    """``repro calibrate``: the run config being calibrated plus the search settings."""

    target: CalibrationTarget = CalibrationTarget.table3
    calibrate: CalibrationSettings = field(default_factory=CalibrationSettings)
    realism: RealismCalibrationSettings = field(default_factory=RealismCalibrationSettings)


@dataclass
class RenderCommandConfig:
    """``repro render``: synthetic RGB-D clips of a generated dataset."""

    seed: int = 0
    data: DataConfig = field(default_factory=DataConfig)
    video: VideoConfig = field(default_factory=VideoConfig)


@dataclass
class ExtractConfig:
    """``repro extract``: a clip directory through a landmark backend -> a landmark table."""

    seed: int = 0
    data: DataConfig = field(default_factory=DataConfig)
    video: VideoConfig = field(default_factory=VideoConfig)
    output: OutputConfig = field(default_factory=OutputConfig)


@dataclass
class RobotCommandConfig:
    """``repro robot``: ``robot.episodes`` seeded episodes of every task -> robot.json."""

    seed: int = 0
    """Seed of each task's first episode."""
    experiment: Optional[str] = None
    """Name of the ``experiment=`` preset (e.g. ``ablation_robot_noise``), recorded with the run."""
    robot: RobotConfig = field(default_factory=RobotConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)


_registered = False


def _project_root() -> str:
    return str(paths.project_root())


def _lexicon() -> str:
    return str(lexicon_dir())


def _pid() -> int:
    import os

    return os.getpid()


def register_resolvers() -> None:
    """Add the ``repro_*`` OmegaConf resolvers (idempotent). Worker processes of a launcher
    need them too, before they resolve a job's config: :mod:`repro.app.sweep` calls this on import,
    and the launcher imports it when it unpickles the sweep callback."""
    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("repro_root"):
        OmegaConf.register_new_resolver("repro_root", _project_root)
    if not OmegaConf.has_resolver("repro_pid"):
        OmegaConf.register_new_resolver("repro_pid", _pid, use_cache=True)
    if not OmegaConf.has_resolver("repro_lexicon"):
        OmegaConf.register_new_resolver("repro_lexicon", _lexicon)


def register() -> None:
    """Store the schemas in Hydra's ConfigStore and add the ``repro_*`` resolvers (idempotent).

    Resolvers: ``${repro_root:}`` the project directory (absolute, so runs started from any
    directory share one MLflow store and one cache); ``${repro_pid:}`` the process id, which
    keeps output directories of processes started in the same microsecond apart;
    ``${repro_lexicon:}`` the fetched real-hands fingerspelling lexicon
    (:func:`repro.data.lexicon.lexicon_dir`, ``make real-hands``).
    """
    global _registered
    if _registered:
        return
    from hydra.core.config_store import ConfigStore

    register_resolvers()
    cs = ConfigStore.instance()
    cs.store(name="base_run", node=RunConfig)
    cs.store(name="base_generate", node=GenerateConfig)
    cs.store(name="base_render", node=RenderCommandConfig)
    cs.store(name="base_extract", node=ExtractConfig)
    cs.store(name="base_robot_cmd", node=RobotCommandConfig)
    cs.store(name="base_calibrate", node=CalibrateConfig)
    _registered = True


def as_plain(obj: Any) -> Any:
    """A JSON-ready copy of a config dataclass / DictConfig (enums as their values)."""
    from dataclasses import asdict, is_dataclass

    if is_dataclass(obj) and not isinstance(obj, type):
        obj = asdict(obj)
    if isinstance(obj, dict):
        return {k: as_plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [as_plain(v) for v in obj]
    if isinstance(obj, Enum):
        return obj.value
    return obj
