"""Report section 1 of a sweep: one comparison table of the claims across groups, then each
group's details.

Each group's verdicts are :func:`repro.claims.judge_claims` over the group's replicates (the
jobs that differ only in ``sweep.replicate_keys``), so a claim is decided on the distribution
over seeds, as the verdict engine defines, not by counting per-seed verdicts.
"""
from __future__ import annotations

from repro.claims import DEFAULT_MIN_REPLICATES, judge_claims
from repro.app.report.cells import SECTION_TITLES, VERDICT_CLASS, paper_text, verdict_cell
from repro.app.report.document import Cell, Paragraph, Section, Table, fmt, interval
from repro.app.report.load import SweepData
from repro.app.report.section_summary import _HOW_TO_READ, stat_text

__all__ = ["group_verdicts", "comparison_table", "summary_sweep", "sweep_title"]


def sweep_title(sweep: SweepData) -> str:
    """The report's title: the sweep's experiment preset, else the directory's name."""
    rep = sweep.completed[0].run if sweep.completed else None
    name = sweep.experiment or (rep.config.get("experiment") if rep is not None else None)
    return f"Reproduction report: {name} (sweep {sweep.name})" if name else f"Reproduction report: sweep {sweep.name}"


def group_verdicts(group) -> list[dict]:
    """Every claim judged over the group's completed replicates (:func:`repro.claims.judge_claims`)."""
    runs = [j.run for j in group.completed]
    if not runs:
        return []
    cfg = runs[0].config
    paper, data = cfg.get("paper") or {}, cfg.get("data") or {}
    specs = paper.get("claims") or []
    return judge_claims(specs, [r.results["metrics"] for r in runs],
                        undefined=[r.results.get("undefined") or {} for r in runs],
                        calibrated=data.get("calibrated_claims") or [], data_source=data.get("source"),
                        min_replicates=int(paper.get("min_replicates") or DEFAULT_MIN_REPLICATES))


def _mean_text(c: dict) -> str:
    if c.get("mean") is None:
        return "-"
    low, high = (c.get("ci") or [None, None])[:2]
    return f"{fmt(c['mean'])} {interval(low, high)} (n={c.get('n')})".replace("  ", " ")


def comparison_table(groups, verdicts: list[list[dict]]) -> Table:
    """Claims as rows, groups as columns: each cell the group's verdict and mean [95 % interval]."""
    judged = [(g, v) for g, v in zip(groups, verdicts) if v]
    first = judged[0][1]
    rows = []
    for i, claim in enumerate(first):
        row = [Cell(claim["id"], code=True), paper_text(claim)]
        for _, v in judged:
            c = v[i]
            row.append(Cell(f"{c['verdict']}: {_mean_text(c)}", cls=VERDICT_CLASS.get(c["verdict"], "mixed")))
        rows.append(row)
    return Table(["claim", "paper", *[f"{g.label} ({len(g.completed)} of {len(g.jobs)})" for g, _ in judged]], rows,
                 caption="claims by group: verdict over the group's replicates, mean [95 % interval] (n)")


def _group_claims_table(group, judged: list[dict]) -> Table:
    """Claims of one group: its verdict over the replicates beside the per-seed verdicts."""
    runs = [j.run for j in group.completed]
    rows = []
    for i, claim in enumerate(judged):
        per_seed = [r.results["claims"][i] for r in runs if i < len(r.results["claims"])]
        verdicts = [c["verdict"] for c in per_seed]
        seeds = ", ".join(f"{n} {v}" for v, n in sorted({v: verdicts.count(v) for v in verdicts}.items()))
        rows.append([Cell(claim["id"], code=True), f"{claim['statement']} ({claim['source']})", paper_text(claim),
                     stat_text(group.stat(claim["metric"])) if claim.get("metric") else "-",
                     verdict_cell(claim["verdict"]), seeds or "-", claim.get("reason", "")])
    return Table(["claim", "statement (where)", "paper", "reproduced: mean [95 % t-interval over seeds]",
                  "verdict (over seeds)", "per-seed verdicts", "why"], rows,
                 caption=f"group {group.label}: {len(group.jobs)} job(s), {len(runs)} completed")


def _jobs_table(sweep: SweepData) -> Table:
    rows = []
    for job in sweep.jobs:
        cls = "ok" if job.run is not None else "bad"
        rows.append([Cell(job.name, code=True), Cell(" ".join(job.overrides), code=True), Cell(job.status, cls=cls),
                     job.reason or ""])
    return Table(["job", "overrides", "status", "note"], rows, caption="jobs of the sweep")


def summary_sweep(sweep: SweepData, groups, source: str, verdicts: list[list[dict]] | None = None) -> Section:
    s = Section("summary", SECTION_TITLES["summary"])
    n_ok = len(sweep.completed)
    s.add(Paragraph(f"Sweep '{sweep.name}': {len(sweep.jobs)} job(s), {n_ok} completed, in {len(groups)} group(s) "
                    f"of overrides other than seeds. Means and 95 % intervals over seeds are {source}.", cls="lead"))
    if groups and groups[0].common:
        s.add(Paragraph("Overrides common to every job: " + " ".join(groups[0].common), cls="small"))
    if verdicts is None:
        verdicts = [group_verdicts(g) for g in groups]
    if any(verdicts):
        s.add(comparison_table(groups, verdicts))
    details = s.sub("summary-groups", "Per-group details")
    for g, v in zip(groups, verdicts):
        if v:
            details.add(_group_claims_table(g, v))
        else:
            details.add(Paragraph(f"group {g.label}: no completed job, no verdicts."))
    details.add(_jobs_table(sweep), Paragraph(_HOW_TO_READ, cls="small"))
    return s
