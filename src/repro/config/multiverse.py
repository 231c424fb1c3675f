"""Schema of a multiverse (``conf/multiverse/<name>.yaml``): the generator knobs the paper does
not fix, their ranges, the design over them and the protocol every world is run with.

The YAML holds only what differs from these defaults; :mod:`repro.multiverse` builds the design
and judges the claims over the worlds, :mod:`repro.app.multiverse` runs them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import List, Optional

from repro.bounds import bounded, seed_field

__all__ = ["DesignMethod", "KnobSpec", "ScreenSpec", "MultiverseConfig", "DEFAULT_RUN_OVERRIDES"]


class DesignMethod(Enum):
    """The space-filling design over the knobs' box (``scipy.stats.qmc``, scrambled and seeded)."""

    sobol = "sobol"
    lhs = "lhs"


@dataclass
class KnobSpec:
    """One axis of the multiverse.

    ``target`` is either a dotted path under ``data.synth`` (``difficulty``,
    ``persons.finger_bone_spread``, ``splits.train_persons``) or ``variability`` (every
    person-to-person spread of the generator times the knob, centres kept: the scale
    ``repro calibrate`` searches). With ``scale: true`` the knob multiplies the target (both
    ends of a uniform range, e.g. ``persons.amplitude``) instead of replacing it.
    ``range_from: realism`` takes ``low`` / ``high`` from the realism-consistent ranges of
    :data:`repro.realism.calibration.KNOB_RANGES` (the knob's last path component names it).
    """

    name: str = ""
    target: str = ""
    low: Optional[float] = None
    high: Optional[float] = None
    range_from: Optional[str] = None
    integer: bool = False
    scale: bool = False
    why: str = ""
    """Why the paper leaves this open (shown in the report)."""


@dataclass
class ScreenSpec:
    """Realism screening of the worlds against the real hand sequences (when they are fetched):
    a world whose realism objective (:func:`repro.realism.distance.objective`: sum over the
    matched statistics of the Wasserstein distance / real 10-90 % spread) exceeds
    ``max_distance`` is listed as screened out and not used."""

    enabled: bool = True
    max_distance: float = bounded(6.0, gt=0)
    videos_per_gesture: int = bounded(6, ge=1)
    seed: int = seed_field(100_002)
    """Seed of the screening clips (>= 100000: disjoint from the reported seeds)."""


DEFAULT_RUN_OVERRIDES = [
    "experiment=paper_tables", "data=synthetic", "robot.enabled=false", "video.detection_probe=null",
    "notes.enabled=false", "eval.workers=1",
]
"""How every world is run: the paper's protocol on the generator's defaults (never the calibrated
preset), without the stages that change no verdict of a world (robot, detection probe, notes)."""


@dataclass
class MultiverseConfig:
    """A declared family of plausible generators and how each is run."""

    name: str = ""
    knobs: List[KnobSpec] = field(default_factory=list)
    n_worlds: int = bounded(64, ge=2, le=4096)
    design: DesignMethod = DesignMethod.sobol
    design_seed: int = seed_field(0)
    seed: int = seed_field(1000)
    """First replicate seed of every world (the paper protocol's, experiment=paper_tables)."""
    n_seeds: int = bounded(20, ge=3, le=1000)
    """Replicates per world: each one experiment of the paper's size."""
    run_overrides: List[str] = field(default_factory=lambda: list(DEFAULT_RUN_OVERRIDES))
    screen: ScreenSpec = field(default_factory=ScreenSpec)
