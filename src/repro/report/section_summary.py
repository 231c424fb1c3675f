"""Report section 1, the summary: the paper's claims and their verdicts (run and sweep)."""
from __future__ import annotations

from repro.report.cells import SECTION_TITLES, VERDICT_CLASS, paper_text
from repro.report.document import Cell, Paragraph, Section, Table, fmt, interval
from repro.report.load import RunData, SweepData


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


def summary_run(run: RunData) -> tuple[Section, list]:
    """The first screen and its figures (the claims' replicate distributions)."""
    from repro.report.section_claims import claims_overview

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


def _group_claims_table(group) -> Table:
    """Claims of one sweep group: mean [95 % interval over seeds] and the verdict of every seed."""
    runs = [j.run for j in group.completed]
    rows = []
    for i, claim in enumerate(runs[0].results["claims"]):
        per_seed = [r.results["claims"][i] for r in runs if i < len(r.results["claims"])]
        verdicts = [c["verdict"] for c in per_seed]
        st = group.stat(claim["metric"])
        reproduced = stat_text(st)
        distinct = sorted(set(verdicts))
        if len(distinct) == 1:
            verdict = f"{distinct[0]} ({len(verdicts)}/{len(verdicts)})" if len(verdicts) > 1 else distinct[0]
            vcell = Cell(verdict, cls=VERDICT_CLASS.get(distinct[0]), strong=True)
        else:
            k = verdicts.count("reproduced")
            vcell = Cell(f"mixed: reproduced in {k}/{len(verdicts)}", cls="mixed", strong=True)
        statuses = sorted({c.get("status", "") for c in per_seed})
        rows.append([Cell(claim["id"], code=True), f"{claim['statement']} ({claim['source']})", paper_text(claim),
                     reproduced, vcell, " / ".join(statuses), "; ".join(dict.fromkeys(c["reason"] for c in per_seed[:1]))])
    return Table(["claim", "statement (where)", "paper", "reproduced: mean [95 % t-interval over seeds]", "verdict (seeds)",
                  "status", "why (first seed)"], rows, caption=f"group {group.label}: {len(group.jobs)} job(s), {len(runs)} completed")


def _jobs_table(sweep: SweepData) -> Table:
    rows = []
    for job in sweep.jobs:
        cls = "ok" if job.run is not None else "bad"
        rows.append([Cell(job.name, code=True), Cell(" ".join(job.overrides), code=True), Cell(job.status, cls=cls),
                     job.reason or ""])
    return Table(["job", "overrides", "status", "note"], rows, caption="jobs of the sweep")


def summary_sweep(sweep: SweepData, groups, source: str) -> Section:
    s = Section("summary", SECTION_TITLES["summary"])
    n_ok = len(sweep.completed)
    s.add(Paragraph(f"Sweep '{sweep.name}': {len(sweep.jobs)} job(s), {n_ok} completed, in {len(groups)} group(s) "
                    f"of overrides other than seeds. Means and 95 % intervals over seeds are {source}.", cls="lead"))
    if groups and groups[0].common:
        s.add(Paragraph("Overrides common to every job: " + " ".join(groups[0].common), cls="small"))
    for g in groups:
        if g.completed:
            s.add(_group_claims_table(g))
        else:
            s.add(Paragraph(f"group {g.label}: no completed job, no verdicts."))
    s.add(_jobs_table(sweep), Paragraph(_HOW_TO_READ, cls="small"))
    return s
