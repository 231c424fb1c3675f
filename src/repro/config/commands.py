"""Top-level schemas of the commands (run, generate, render, extract, calibrate, robot)."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import Enum
from typing import List, Optional

from repro.bounds import SEED_MAX, bounded, seed_field
from repro.config.paper import PaperConfig
from repro.config.robot import RobotConfig
from repro.config.stages import (
    BaselineConfig, BudgetConfig, CacheConfig, DataConfig, EvalConfig, FeatureConfig, MetricsConfig, ModelConfig,
    NotesConfig, SweepConfig, TrackingConfig, VotingConfig,
)
from repro.config.video import VideoConfig

__all__ = [
    "OutputConfig", "DataCommandConfig", "GenerateConfig", "RunConfig", "RUN_KEY_EXCLUDE",
    "CalibrationSettings", "CalibrationTarget", "RealismCalibrationSettings", "CalibrateConfig",
    "ClipCommandConfig", "RenderCommandConfig", "ExtractConfig", "RobotCommandConfig", "SEARCH_SEED", "SEEDS_PER_CANDIDATE",
]


def table_formats() -> list[str]:
    """The formats the landmark table writer knows."""
    from repro.data.table import TABLE_FORMATS

    return list(TABLE_FORMATS)


@dataclass
class OutputConfig:
    table_format: str = bounded("csv.gz", options=table_formats)
    """Landmark table format written by ``repro generate``: csv, csv.gz or parquet."""


@dataclass
class DataCommandConfig:
    """What every command that reads or makes a dataset starts from: the seed and the data group.

    The other command schemas extend it (dataclass fields of a base come first), so the seed and
    the data schema of ``generate``, ``run``, ``render``, ``extract`` and ``calibrate`` are one.
    """

    seed: int = seed_field(0)
    data: DataConfig = field(default_factory=DataConfig)
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    """The estimated memory and work a command may take (:mod:`repro.config.budget`)."""


@dataclass
class GenerateConfig(DataCommandConfig):
    """``repro generate``: synthetic data to a landmark table + manifest."""

    output: OutputConfig = field(default_factory=OutputConfig)


@dataclass
class RunConfig(DataCommandConfig):
    """``repro run``: the paper's recognition experiment."""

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
    name: Optional[str] = None
    """A name you choose for the run (``name=baseline-v2``), shown by ``repro ls`` and compared by
    ``repro diff``; a label only: it is not part of the run key."""
    tags: List[str] = field(default_factory=list)
    """Labels you choose (``tags=[ablation,friday]``), shown by ``repro ls``; not part of the run key."""

    def __post_init__(self) -> None:
        # The one place stage seeds are linked to the run seed: None means "the run's seed",
        # so RunConfig(seed=3) fits with seed 3 whether it was composed by Hydra or built here.
        if self.model.random_state is None:
            self.model = replace(self.model, random_state=self.seed)
        if self.baseline.seed is None:
            self.baseline = replace(self.baseline, seed=self.seed)


RUN_KEY_EXCLUDE = ("tracking", "cache", "sweep", "budget", "name", "tags")
"""Sections and labels of :class:`RunConfig` that change how a run is recorded, not what it computes
(``budget`` only decides whether it may start); they are left out of the run key (the config hash
that resume and the cache match on)."""


@dataclass
class CalibrationSettings:
    """What ``repro calibrate`` searches for (see :mod:`repro.app.calibrate`)."""

    target: Optional[float] = None
    """Mean training silhouette to reach; ``None``: the paper's value of the first of
    ``calibrated_claims`` (Table III's GMM score, from conf/paper/claims.yaml)."""
    tolerance: Optional[float] = bounded(None, gt=0)
    """Accepted distance of the mean over seeds from the target; ``None``: derived from the
    seed-to-seed spread, the half-width of the 95 % t-interval of a mean over ``seeds``
    (:func:`repro.app.calibrate.derived_tolerance`). A value below that is refused: the search
    would be fitting seed noise."""
    seeds: List[int] = field(default_factory=lambda: list(range(20)))
    """Seeds the mean silhouette is taken over (common to every candidate, so candidates
    differ by the knob only); at least :data:`repro.app.calibrate.MIN_SEEDS`."""
    difficulty_grid: List[float] = field(default_factory=lambda: [0.0, 0.5, 1.0, 2.0, 4.0, 8.0])
    """Where the response of the silhouette to ``data.synth.difficulty`` is measured first."""
    variability_bounds: List[float] = field(default_factory=lambda: [0.0, 1.0])
    """Search interval of the person-variability scale (1 = the generator's defaults), used
    when difficulty alone cannot reach the target."""
    max_evals: int = bounded(20, ge=1)
    """Bisection steps at most (each is one pipeline fit per seed)."""
    output: Optional[str] = None
    """Where ``install=true`` puts the preset; ``None``: ``<conf>/data/paper_calibrated.yaml``."""
    install: bool = False
    """Also install the preset into ``conf/`` (a committed file); by default it is written to the
    run directory only (``paper_calibrated.yaml`` beside ``calibration.json``)."""
    calibrated_claims: List[str] = field(default_factory=lambda: ["table3_silhouette_proposed"])
    """The claim the preset marks ``calibrated``: the search's one target. More than one is refused
    (the baseline's Table III score is never a target, so it stays out of sample)."""


class CalibrationTarget(Enum):
    """What ``repro calibrate`` tunes the generator to."""

    table3 = "table3"
    """Table III's training silhouette (``calibrate.*``; writes conf/data/paper_calibrated.yaml)."""
    realism = "realism"
    """Real hands' realism statistics (``realism.*``; never a silhouette or an accuracy)."""


SEARCH_SEED = 100_000
"""First seed of the realism search; disjoint from the reported seeds (0-99)."""
SEEDS_PER_CANDIDATE = 4
"""Seeds whose clips are pooled to judge one realism candidate (and to check the result on fresh ones)."""


@dataclass
class RealismCalibrationSettings:
    """``repro calibrate target=realism`` (:func:`repro.app.calibrate_realism.calibrate_to_realism`)."""

    lexicon: Optional[str] = None
    """Directory of real ``.pose`` clips with ``index.csv``; ``None``: the fetched lexicon
    (``make real-hands``)."""
    hand: str = "right"
    seed: int = bounded(SEARCH_SEED, ge=SEARCH_SEED, le=SEED_MAX)
    """Search seed (>= 100000: disjoint from the reported seeds 0-99); checked on seed + 1."""
    videos_per_gesture: int = bounded(20, ge=1)
    """Synthetic clips per view-matched gesture for each candidate."""
    candidates: int = bounded(48, ge=1)
    """Points of the search's Latin hypercube per round."""
    rounds: int = bounded(2, ge=1)
    """Rounds of the design: the knobs' whole box, then boxes of half the width around the best."""
    seeds_per_candidate: int = bounded(SEEDS_PER_CANDIDATE, ge=1, le=50)
    """Seeds whose clips are pooled per candidate (and fresh ones to check the result)."""
    install: bool = False
    """Also install the preset as ``conf/data/realistic.yaml`` (else only the run directory)."""
    accept_not_closer: List[str] = field(default_factory=list)
    """Matched statistics the preset may be installed without being nearer the real hands than the
    default on (each named in the preset's header as accepted, with why); any other that is not
    nearer still blocks the install."""
    base: Optional[str] = None
    """A data preset (name under ``conf/data/``, e.g. ``realistic``) whose ``synth`` settings the
    search starts from instead of the generator's defaults; the result is still judged against the
    defaults. ``None``: the defaults."""
    knobs: List[str] = field(default_factory=list)
    """The realism knobs searched (names of ``repro.realism.calibration.KNOB_RANGES``), the others
    kept at the start's values; empty: all."""


@dataclass
class CalibrateConfig(RunConfig):
    """``repro calibrate``: the run config being calibrated plus the search settings."""

    target: CalibrationTarget = CalibrationTarget.table3
    calibrate: CalibrationSettings = field(default_factory=CalibrationSettings)
    realism: RealismCalibrationSettings = field(default_factory=RealismCalibrationSettings)


@dataclass
class ClipCommandConfig(DataCommandConfig):
    """What the commands on RGB-D clips share: the dataset and the video settings (camera,
    codec, landmark backend), so ``render`` draws clips with the camera ``extract`` reads them with."""

    video: VideoConfig = field(default_factory=VideoConfig)


@dataclass
class RenderCommandConfig(ClipCommandConfig):
    """``repro render``: synthetic RGB-D clips of a generated dataset."""


@dataclass
class ExtractConfig(ClipCommandConfig):
    """``repro extract``: a clip directory through a landmark backend -> a landmark table."""

    output: OutputConfig = field(default_factory=OutputConfig)


@dataclass
class RobotCommandConfig:
    """``repro robot``: ``robot.episodes`` seeded episodes of every task -> robot.json."""

    seed: int = seed_field(0)
    """Seed of each task's first episode."""
    experiment: Optional[str] = None
    """Name of the ``experiment=`` preset (e.g. ``ablation_robot_noise``), recorded with the run."""
    robot: RobotConfig = field(default_factory=RobotConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
