"""Structured-config schemas of every config group, registered in Hydra's ConfigStore.

The dataclasses here are the schema: ``conf/<group>/*.yaml`` files are merged into them, so a
misspelt key, a wrong type or an unknown choice (the ``Enum`` fields) fails when the config is
composed, with Hydra's own message, before any work starts. Ranges and string options that a
type cannot express are declared beside each field (:mod:`repro.bounds`) and checked right
after composition by :mod:`repro.config.validation`, which walks the schema.

The package imports no Hydra at import time: the pipeline can build these dataclasses directly
(``OmegaConf.to_object`` turns a composed config back into them). :func:`register` does the
ConfigStore work for the command-line shell.

One module a job; this package re-exports their public names, so callers import from
``repro.config``:

* :mod:`repro.config.options` -- the option enums, built from the stages' own option lists;
* :mod:`repro.config.stages` -- the run's stage groups (data ... sweep);
* :mod:`repro.config.paper` -- claims and interpretations of the paper;
* :mod:`repro.config.robot` -- the robot group;
* :mod:`repro.config.video` -- the video group;
* :mod:`repro.config.commands` -- each command's top-level schema;
* :mod:`repro.config.registration` -- ConfigStore registration, resolvers, :func:`as_plain`.
"""
from __future__ import annotations

from repro.config.commands import (
    RUN_KEY_EXCLUDE, CalibrateConfig, CalibrationSettings, CalibrationTarget, DataCommandConfig,
    ExtractConfig, GenerateConfig, OutputConfig, RealismCalibrationSettings, RenderCommandConfig,
    RobotCommandConfig, RunConfig,
)
from repro.config.multiverse import DesignMethod, KnobSpec, MultiverseConfig, ScreenSpec
from repro.config.options import (
    Backend, CovarianceType, DataSource, FeatureKind, Granularity, InitParams, Mapping, Normalisation,
    VotingRule, ZReference,
)
from repro.config.paper import ClaimRule, ClaimSpec, EvidenceClass, InterpretationSpec, PaperConfig
from repro.config.registration import as_plain, register, register_resolvers
from repro.config.robot import PerceptionConfig, RobotConfig, RobotStepBudgets, SkillConfig
from repro.config.stages import (
    BaselineConfig, BudgetConfig, CacheConfig, DataConfig, EvalConfig, EvalMode, FeatureConfig, MetricsConfig,
    ModelConfig, NotesConfig, SweepConfig, TrackingConfig, VotingConfig,
)
from repro.config.video import VideoConfig

__all__ = [
    # options
    "DataSource", "FeatureKind", "Normalisation", "ZReference", "Backend", "CovarianceType",
    "InitParams", "Granularity", "Mapping", "VotingRule",
    # stages
    "DataConfig", "FeatureConfig", "ModelConfig", "VotingConfig", "MetricsConfig", "BaselineConfig",
    "NotesConfig", "EvalMode", "EvalConfig", "TrackingConfig", "CacheConfig", "SweepConfig", "BudgetConfig",
    # paper
    "ClaimRule", "EvidenceClass", "ClaimSpec", "InterpretationSpec", "PaperConfig",
    # robot, video
    "RobotStepBudgets", "SkillConfig", "PerceptionConfig", "RobotConfig", "VideoConfig",
    # commands
    "OutputConfig", "DataCommandConfig", "GenerateConfig", "RunConfig", "RUN_KEY_EXCLUDE",
    "CalibrationSettings", "CalibrationTarget", "RealismCalibrationSettings", "CalibrateConfig",
    "RenderCommandConfig", "ExtractConfig", "RobotCommandConfig",
    # multiverse
    "DesignMethod", "KnobSpec", "ScreenSpec", "MultiverseConfig",
    # registration
    "register", "register_resolvers", "as_plain",
]
