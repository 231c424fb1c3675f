"""The report's first screen: every claim with its replicate distribution, class and verdict.

Measured claims (the only evidence) come first, each with the paper's value, the mean and 95 %
interval over the run's replicate seeds, and its verdict; a strip plot shows every seed's value
against the paper's. Claims of the other classes follow in a table of their own, so no count of
"reproduced" ever includes a number set by the configuration or tuned by the calibration. The
rules and classes are explained with the texts of :mod:`repro.claims`, and the readings this
project makes where the paper is silent are listed with the ablation that measures them.
"""
from __future__ import annotations

from typing import Any

from repro.claims import CLASS_DOCS, EVIDENCE, RULE_DOCS, summary_line
from repro.app.report.cells import SECTION_TITLES, paper_text, verdict_cell
from repro.app.report.first_screen import counts_text, interval_label
from repro.app.report.document import Cell, FigureBlock, Paragraph, Section, Table, fmt, interval
from repro.app.report.load import RunData

__all__ = ["claims_overview", "lead_text", "interpretations_section", "distribution_text"]


def distribution_text(claim: dict[str, Any]) -> str:
    """``mean [low, high] (n=20)`` of a claim's replicate values; counts equal in every seed once."""
    n, mean = claim.get("n"), claim.get("mean")
    if mean is None:
        return "-"
    low, high = (claim.get("ci") or [None, None])[:2]
    if low is not None and low == high:
        return f"{fmt(int(mean) if float(mean).is_integer() else mean)} (all {n})"
    return f"{fmt(mean)} {interval(low, high)} (n={n})".replace("  ", " ")


def _seeds_text(run: RunData) -> str:
    reps = run.results.get("replicates") or []
    if len(reps) < 2:
        return f"one seed ({run.results['config']['seed']}): no measured claim can be decided by one seed"
    seeds = [r["seed"] for r in reps]
    return f"{len(seeds)} replicate seeds ({seeds[0]}-{seeds[-1]})"


def _holm_text(claim: dict[str, Any]) -> str:
    """The verdict at a family-wise 5 % level beside the raw one (results from before it: '-')."""
    if claim.get("p_holm") is None:
        return "-" if "verdict_holm" not in claim else f"{claim['verdict_holm']} (no test)"
    return f"{claim['verdict_holm']} (p = {claim['p_holm']:.3g})"


def _measured_table(claims: list[dict]) -> Table:
    rows = []
    for c in claims:
        rows.append([
            Cell(c["id"], code=True), f"{c['statement']} ({c['source']})", paper_text(c),
            distribution_text(c), interval_label(c), verdict_cell(c["verdict"]), _holm_text(c), c.get("reason", ""),
        ])
    return Table(["claim", "statement (where)", "paper", "measured: mean [interval] (n)", "the interval; n counts",
                  "verdict", "after Holm (p)", "why"], rows,
                 caption="Measured claims, the evidence: the metric over the replicate seeds (for a "
                         "comparison, the paired difference; for the axis claims, the margin).")


def _other_table(claims: list[dict]) -> Table:
    rows = [[Cell(c["id"], code=True), f"{c['statement']} ({c['source']})", c["class"], paper_text(c),
             distribution_text(c), c.get("check") or "-", c.get("reason", "")] for c in claims]
    return Table(["claim", "statement (where)", "class", "paper", "replicates", "check", "why it is not evidence"],
                 rows, caption="Claims that are not evidence (never counted as reproduced).")


def _rules_table(claims: list[dict]) -> Table:
    used = list(dict.fromkeys(c["rule"] for c in claims))
    rows = [[Cell(r, code=True), RULE_DOCS[r]] for r in used if r in RULE_DOCS]
    rows += [[Cell(k), v] for k, v in CLASS_DOCS.items()]
    return Table(["rule or class", "meaning"], rows, caption="How the verdicts are decided (repro.claims).")


def lead_text(run: RunData) -> str:
    """The first screen's sentence: the verdict counts and what the claims were judged over."""
    return f"{counts_text(run.results['claims'])} Judged over {_seeds_text(run)}."


def claims_overview(run: RunData) -> tuple[list, Any]:
    """Blocks of the summary section (the verdict engine's summary line, the measured claims in
    full with the reasons, the others, the rules) and the strip-plot figure (``None`` when nothing
    to plot)."""
    from repro.app.report.figure_claims import claim_distributions

    claims = run.results["claims"]
    measured = [c for c in claims if c.get("class") == EVIDENCE]
    other = [c for c in claims if c.get("class") != EVIDENCE]
    fig = claim_distributions(measured)
    blocks: list = [Paragraph(f"{summary_line(claims)} Judged over {_seeds_text(run)}.", cls="lead"),
                    _measured_table(measured)]
    if fig is not None:
        blocks.append(FigureBlock(fig))
    blocks += [_other_table(other), _rules_table(claims)]
    return blocks, fig


def _sensitivity_text(entry: dict[str, Any] | None, item: dict[str, Any]) -> str:
    if entry is None:
        how = ("not measured for this run (python -m repro.app.sensitivity RUN_DIR)" if item.get("alternative_overrides")
               else "not measurable here")
        return how + (f"; ablation: experiment={item['ablation']}" if item.get("ablation") else "")
    changed = entry.get("changed") or []
    if not changed:
        return f"no measured verdict changes (rerun over {entry.get('n_replicates')} replicates)"
    return "; ".join(f"{c['id']}: {c['from']} -> {c['to']}" for c in changed) + (
        f" (rerun over {entry.get('n_replicates')} replicates)")


def interpretations_section(run: RunData | None) -> Section:
    """The readings this project makes where the paper is silent, with the ablation measuring each."""
    items = [] if run is None else (run.results.get("config", {}).get("paper", {}) or {}).get("interpretations") or []
    if not items:
        return Section("interpretations", SECTION_TITLES["interpretations"]).add(
            Paragraph("This run's config lists no interpretations (conf/paper/interpretations.yaml)."))
    used: dict[str, list[str]] = {}
    for c in run.results["claims"]:
        for ref in c.get("interpretations") or []:
            used.setdefault(ref, []).append(c["id"])
    measured = (run.sensitivity or {}).get("interpretations", {}) if run is not None else {}
    rows = []
    for it in items:
        rows.append([
            Cell(it["id"], code=True), it.get("topic", ""), f"\u201c{it.get('paper_says', '')}\u201d ({it.get('source', '')})",
            it.get("our_reading", ""), it.get("alternative", ""),
            Cell(" ".join(it.get("alternative_overrides") or []) or "no override expresses it", code=True),
            _sensitivity_text(measured.get(it["id"]), it),
            ", ".join(used.get(it["id"], [])) or "-",
        ])
    s = Section("interpretations", SECTION_TITLES["interpretations"])
    s.add(Paragraph("Every entry is this project's interpretation, not the paper's statement. 'Measured "
                    "sensitivity' is a rerun of this run's protocol (same seeds) with the overrides beside it "
                    "(python -m repro.app.sensitivity, sensitivity.json): the measured claims whose verdict changes."),
          Table(["id", "topic", "the paper says", "our reading", "the alternative", "rerun with", "measured sensitivity",
                 "claims resting on it"], rows))
    return s
