"""Report section 1, the summary: the paper's claims and their verdicts (run and sweep)."""
from __future__ import annotations

from repro.report.cells import SECTION_TITLES, paper_text, reproduced_text, verdict_cell
from repro.report.document import Cell, Paragraph, Section, Table, fmt, interval
from repro.report.load import RunData, SweepData


def _claims_table(claims: list[dict]) -> Table:
    rows = []
    for c in claims:
        rows.append([
            Cell(c["id"], code=True),
            f"{c['statement']} ({c['source']})",
            paper_text(c),
            reproduced_text(c),
            verdict_cell(c["verdict"]),
            c.get("status", ""),
            c.get("reason", ""),
        ])
    return Table(["claim", "statement (where)", "paper", "reproduced [95 % interval]", "verdict", "status", "why"], rows)


def _verdict_counts(verdicts: list[str]) -> str:
    from collections import Counter

    counts = Counter(verdicts)
    order = ["reproduced", "not reproduced", "not applicable"]
    parts = [f"{counts[k]} {k}" for k in order if counts[k]] + [f"{n} {k}" for k, n in sorted(counts.items()) if k not in order]
    return ", ".join(parts)


_HOW_TO_READ = (
    "How to read the verdicts: 'reproduced' means the rule in conf/paper/claims.yaml holds for this "
    "run (within: |reproduced - paper| <= tolerance; greater: the proposed model beats the baseline; "
    "interval_overlap: the 95 % intervals overlap; equals / at_most: as named). 'not applicable' means "
    "the metric was not measured here, with the reason. Status 'calibrated' marks a claim whose metric "
    "was used to tune the synthetic data, so agreement there is by construction; 'out-of-sample' claims "
    "were not used for tuning. The tolerances are the project's judgement, not the paper's: the paper "
    "reports no spread."
)


def summary_run(run: RunData) -> Section:
    s = Section("summary", SECTION_TITLES["summary"])
    claims = run.results["claims"]
    s.add(Paragraph(f"{len(claims)} claims of the paper checked against run '{run.name}': "
                    f"{_verdict_counts([c['verdict'] for c in claims])}.", cls="lead"))
    s.add(_claims_table(claims), Paragraph(_HOW_TO_READ, cls="small"))
    return s


def stat_text(st) -> str:
    """``mean [low, high] (n=3)``; a value equal in every seed (a count) once, without interval."""
    if st.mean is None:
        return "- (n=0)"
    if st.std == 0:
        v = st.mean
        return f"{fmt(int(v) if float(v).is_integer() else v)} (all {st.n} seeds)"
    return f"{fmt(st.mean)} {interval(st.low, st.high)} (n={st.n})".replace("  ", " ")
