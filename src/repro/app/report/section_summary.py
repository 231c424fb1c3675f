"""Report section 1, the summary of a run (the first screen: :mod:`repro.app.report.section_claims`)
and the texts the sweep summary shares (:mod:`repro.app.report.section_sweep`)."""
from __future__ import annotations

from repro.claims import CLASS_DOCS, RULE_DOCS
from repro.app.report.cells import SECTION_TITLES
from repro.app.report.document import Section, fmt, interval
from repro.app.report.load import RunData


_HOW_TO_READ = (
    "How to read the verdicts: each claim is judged over replicates (seeds, or the declared "
    "sweep.replicate_keys) by its rule in conf/paper/claims.yaml; only class 'measured' is evidence. "
    + " ".join(f"{rule}: {text}" for rule, text in RULE_DOCS.items())
    + " Classes: " + "; ".join(f"{k}: {v}" for k, v in CLASS_DOCS.items()) + "."
)


def summary_run(run: RunData) -> tuple[Section, list]:
    """The first screen and its figures (the claims' replicate distributions)."""
    from repro.app.report.section_claims import claims_overview

    s = Section("summary", SECTION_TITLES["summary"])
    blocks, fig = claims_overview(run)
    s.add(*blocks)
    return s, [fig] if fig is not None else []


def stat_text(st) -> str:
    """``mean [low, high] (n=3)``; a value equal in every seed (a count) once, without interval."""
    if st.mean is None:
        return "- (n=0)"
    if st.std == 0:
        v = st.mean
        return f"{fmt(int(v) if float(v).is_integer() else v)} (all {st.n} seeds)"
    return f"{fmt(st.mean)} {interval(st.low, st.high)} (n={st.n})".replace("  ", " ")
