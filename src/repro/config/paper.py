"""Schema of the paper group: the paper's claims, how each is judged, and the readings made."""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Dict, List, Optional

from repro.bounds import bounded

__all__ = ["ClaimRule", "EvidenceClass", "PaperEntry", "ClaimSpec", "InterpretationSpec", "PaperConfig",
           "DEFAULT_MIN_REPLICATES"]


class ClaimRule(Enum):
    """How a claim is judged over replicates (the texts: ``repro.claims.RULE_DOCS``)."""

    within = "within"
    """95 % CI of the replicate mean inside paper +/- tolerance (equivalence of the mean)."""
    predictive = "predictive"
    """The paper's value against the predictive distribution of one paper-sized experiment."""
    greater = "greater"
    """Paired effects metric - compare_to: supported, contradicted, equivalent (TOST) or not robust."""
    proportion = "proportion"
    """The paper's count (48 of 50) against a beta-binomial predictive of one paper-sized experiment."""
    at_most = "at_most"
    at_least = "at_least"
    equals = "equals"
    all_true = "all_true"
    """A property holding in every replicate (EM converges)."""
    rate_at_least = "rate_at_least"
    """A pooled success rate whose trials are the replicates (robot episodes), by its Wilson interval."""
    dominant_axes = "dominant_axes"
    """A gesture's variance lies mostly along the named axes (Figs. 4 and 6)."""
    paper_rate_range = "paper_rate_range"
    """The paper's own numbers: a stated rate range against the one count it gives."""
    realtime_budget = "realtime_budget"
    """The paper's own arithmetic: s/frame x frames against the clip's duration."""


class EvidenceClass(Enum):
    """What agreement with a claim is worth (the texts: ``repro.claims.CLASS_DOCS``)."""

    measured = "measured"
    conditioning = "conditioning"
    by_construction = "by construction"
    calibrated = "calibrated"
    not_comparable = "not comparable"
    paper_inconsistency = "paper inconsistency"


@dataclass
class PaperEntry:
    """What every entry of the paper group has: an id and the place in the paper it is about."""

    id: str = "?"
    source: str = ""
    """Where the paper says it (table, section)."""


@dataclass
class ClaimSpec(PaperEntry):
    """One number or statement of the paper and how a reproduction is judged against it."""

    statement: str = ""
    heading: str = ""
    """A short plain-language heading (the report's first screen); empty: the statement."""
    metric: str = ""
    """Key in results.json ``metrics`` (for ``dominant_axes``: the prefix of
    ``<metric>_<gesture>_<axis>``)."""
    rule: ClaimRule = ClaimRule.within
    evidence: EvidenceClass = EvidenceClass.measured
    evidence_by_source: Optional[Dict[str, EvidenceClass]] = None
    """Class per ``data.source`` when it depends on the data (axis claims: by construction on
    synthetic data, measured on imported or real data)."""
    paper_value: Optional[float] = None
    tolerance: float = bounded(0.0, ge=0)
    compare_to: Optional[str] = None
    margin_from: List[str] = field(default_factory=list)
    """``greater``: two claim ids whose paper values' difference is the paper's own margin."""
    paper_interval: Optional[List[float]] = None
    paper_interval_kind: str = ""
    """How ``paper_interval`` was made (e.g. "Wilson 95 % of 48/50"), shown beside it."""
    paper_successes: Optional[int] = bounded(None, ge=0)
    paper_trials: Optional[int] = bounded(None, ge=1)
    successes_metric: Optional[str] = None
    trials_metric: Optional[str] = None
    """``proportion``: the paper's k of n and the metrics giving each replicate's k and n."""
    units_metric: Optional[str] = None
    """``proportion``: the metric giving each replicate's number of persons its trials come from;
    trials = persons is the paper's protocol (one test per person), more trials than persons
    are tests clustered by person, which the reason states."""
    gesture: Optional[str] = None
    axes: List[str] = field(default_factory=list)
    among: List[str] = field(default_factory=lambda: ["x", "y", "z"])
    """``dominant_axes``: the gesture, its dominant axes and the axes compared."""
    paper_numbers: Dict[str, float] = field(default_factory=dict)
    """``realtime_budget``: seconds_per_frame, frames, clip_seconds; ``paper_rate_range``:
    range_low, range_high, successes, trials -- as the paper states them."""
    min_replicates: Optional[int] = bounded(None, ge=1)
    """Replicates needed to decide this (measured) claim; ``None``: ``paper.min_replicates``."""
    interpretations: List[str] = field(default_factory=list)
    """Ids in ``paper.interpretations`` this claim's verdict depends on."""
    note: str = ""


@dataclass
class InterpretationSpec(PaperEntry):
    """A reading this project makes where the paper is silent or unclear."""

    topic: str = ""
    paper_says: str = ""
    """Quote or paraphrase of the paper."""
    our_reading: str = ""
    alternative: str = ""
    ablation: Optional[str] = None
    """``conf/experiment/<ablation>.yaml`` that measures the sensitivity; ``None``: none can."""
    alternative_overrides: List[str] = field(default_factory=list)
    """Overrides that switch the run to the alternative reading (empty: not expressible here).
    ``python -m repro.app.sensitivity RUN_DIR`` reruns the run's protocol under each and records how
    the verdicts move (``sensitivity.json``); measured numbers never live in the config."""


DEFAULT_MIN_REPLICATES = 5
"""Fewest replicates that may decide a measured claim (below: ``inconclusive``)."""


@dataclass
class PaperConfig:
    claims: List[ClaimSpec] = field(default_factory=list)
    interpretations: List[InterpretationSpec] = field(default_factory=list)
    min_replicates: int = bounded(DEFAULT_MIN_REPLICATES, ge=1)
    """Fewest replicates that decide a measured claim (below: ``inconclusive``)."""
