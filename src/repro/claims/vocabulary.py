"""The words of a verdict: verdicts, evidence classes and what each class means."""
from __future__ import annotations

from repro.config.paper import DEFAULT_MIN_REPLICATES  # the paper schema's default

__all__ = ["VERDICTS", "EVIDENCE", "EVIDENCE_CLASSES", "CLASS_DOCS", "DEFAULT_MIN_REPLICATES"]

VERDICTS = (
    "reproduced",
    "not reproduced",
    "inconclusive",
    "no detectable difference",
    "contradicted",
    "not applicable",
    "consistent",
    "inconsistent",
    "supported",
    "equivalent",
    "not robust",
)
"""Every verdict a claim can get. ``consistent`` / ``inconsistent``: the paper's value against one
paper-sized experiment; ``supported`` / ``contradicted`` / ``equivalent`` (within the stated
margin, by TOST) / ``not robust``: a comparison (:mod:`repro.claims.estimands`)."""

EVIDENCE = "measured"
"""The one evidence class: out-of-sample measurement."""

EVIDENCE_CLASSES = (EVIDENCE, "conditioning", "by construction", "calibrated", "not comparable", "paper inconsistency")

CLASS_DOCS: dict[str, str] = {
    "measured": "out-of-sample evidence: measured on data that were not tuned to it; the only class counted",
    "conditioning": "an observation of the paper's world that the multiverse's worlds are conditioned on "
    "(repro.multiverse: a world is kept when a paper-sized experiment in it makes the paper's value plausible), "
    "or a consequence of it: never evidence",
    "by construction": "set by the configuration (dataset sizes, or what the synthetic generator is "
    "programmed to do) or guaranteed by the method (EM's likelihood cannot decrease): agreement says "
    "nothing about the paper",
    "calibrated": "the data were tuned to hit this value (the data preset's calibrated_claims): never evidence",
    "not comparable": "measured with another detector, on other hardware, or on a simulated stand-in (the "
    "robot arm with scripted skills) instead of the paper's setup",
    "paper inconsistency": "the paper contradicts itself or its own arithmetic; decided from the paper's numbers",
}

