"""The report's first screen: one row per measured claim -- a short plain-language heading, the
verdict, the paper's value and the measured one, each interval labelled by its kind -- above the
table of contents.

The table is built from :class:`VerdictRow` values, not from a run, so any source of verdicts can
fill it: a run's claims (:func:`rows_from_claims`), a sweep's groups (:func:`rows_from_groups`),
or verdicts judged across several worlds (a row's ``verdict`` then says "robust: consistent" or
"world-dependent", and ``note`` why).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from repro.claims import CI_KINDS, EVIDENCE, summary_counts
from repro.app.report.cells import SECTION_TITLES, verdict_cell
from repro.app.report.document import Cell, Paragraph, Section, Table, fmt, interval
from repro.app.report.multiverse import shares_text

__all__ = ["FIRST_SCREEN_ID", "VerdictRow", "counts_text", "first_screen", "interval_label", "measured_text", "paper_value_text",
           "rows_from_claims", "rows_from_groups", "rows_from_multiverse"]

FIRST_SCREEN_ID = "verdicts"
"""The element id of the first-screen table (the screenshot test measures it)."""


@dataclass
class VerdictRow:
    """One claim on the first screen. ``verdict`` colours the cell by its first word that is a
    verdict (``verdict_cls`` overrides); ``note`` is shown under the verdict."""

    claim_id: str
    heading: str
    verdict: str
    paper: str
    measured: str
    note: str = ""
    verdict_cls: str | None = None


def paper_value_text(claim: dict[str, Any]) -> str:
    """The paper's value, and its interval labelled by how it was made."""
    v = claim.get("paper_value")
    if v is None:
        text = "no value (a direction)" if claim.get("rule") == "greater" else "-"
    else:
        text = fmt(int(v) if claim.get("rule") == "equals" and float(v).is_integer() else v)
    iv = claim.get("paper_interval")
    if iv:
        kind = claim.get("paper_interval_kind") or "interval of unrecorded kind"
        text += f" {interval(*iv)} ({kind})"
    if claim.get("rule") == "within" and claim.get("tolerance"):
        text += f" +/- {fmt(claim['tolerance'], 3)} (tolerance)"
    return text


def counts_text(claims: Sequence[dict[str, Any]]) -> str:
    """``10 measured claims, the evidence: 2 reproduced, 3 consistent, ... 19 claims are not
    evidence (14 by construction, ...): section 1.`` -- counts only; the ids are in the table."""
    c = summary_counts(claims)
    measured = {k: n for k, n in c["measured"].items() if n}
    n = sum(measured.values())
    text = f"{n} measured claim{'s' if n != 1 else ''}, the evidence" + (
        ": " + ", ".join(f"{k} {'not measured' if v == 'not applicable' else v}" for v, k in measured.items())
        if measured else "") + "."
    other = {cls: len(ids) for cls, ids in c["other"].items() if ids}
    if other:
        m = sum(other.values())
        text += (f" {m} claim{'s are' if m != 1 else ' is'} not evidence ("
                 + ", ".join(f"{k} {cls}" for cls, k in other.items()) + "): section 1.")
    return text


def _kind(claim: dict[str, Any]) -> tuple[str | None, str]:
    spec = CI_KINDS.get(claim.get("rule") or "")
    kind = claim.get("ci_kind") or (spec.kind if spec else None)
    return kind, spec.n_of if spec else "replicates"


def interval_label(claim: dict[str, Any]) -> str:
    """What a claim's ``ci`` and ``n`` are: ``Student-t 95 % of the mean; n: replicates``."""
    kind, n_of = _kind(claim)
    return f"{kind or 'no interval'}; n: {n_of}"


def measured_text(claim: dict[str, Any]) -> str:
    """``mean [low, high] (kind), n = 20 replicates``, plus a predictive interval where the rule
    has one (what one paper-sized experiment could show)."""
    mean = claim.get("mean")
    if mean is None:
        return "not measured"
    kind, n_of = _kind(claim)
    low, high = (claim.get("ci") or [None, None])[:2]
    text = fmt(mean)
    if low is not None and high is not None:
        text += f" {interval(low, high)} ({kind or 'interval of unrecorded kind'})"
    text += f", n = {claim.get('n')} {n_of}"
    details = claim.get("details") or {}
    pred = details.get("predictive_interval") or [None, None]
    if claim.get("rule") == "proportion" and pred[0] is not None:
        trials = (details.get("count_check") or {}).get("n_new")
        text += f"; one {trials}-test experiment: {pred[0]}-{pred[1]} correct (beta-binomial predictive 95 %)"
    elif claim.get("rule") == "predictive" and pred[0] is not None and pred[1] is not None:
        text += f"; one experiment: {interval(*pred)} (predictive 95 %)"
    return text


def rows_from_claims(claims: Sequence[dict[str, Any]]) -> list[VerdictRow]:
    """The measured claims of a run (the only evidence), in the ledger's order."""
    return [VerdictRow(c["id"], c.get("heading") or c.get("statement") or c["id"], c["verdict"],
                       paper_value_text(c), measured_text(c))
            for c in claims if c.get("class") == EVIDENCE]


def rows_from_groups(labels: Sequence[str], verdicts: Sequence[Sequence[dict[str, Any]]]) -> list[VerdictRow]:
    """A sweep's measured claims: one row per claim; the verdict is the groups' common one, or
    says that it depends on the group (each group's verdict and measurement in the cell)."""
    judged = [(label, v) for label, v in zip(labels, verdicts) if v]
    if not judged:
        return []
    rows = []
    for i, claim in enumerate(judged[0][1]):
        if claim.get("class") != EVIDENCE:
            continue
        per_group = [(label, v[i]) for label, v in judged]
        words = [c["verdict"] for _, c in per_group]
        if len(set(words)) == 1:
            verdict, cls = words[0], None
        else:
            counts = {w: words.count(w) for w in dict.fromkeys(words)}
            verdict = "depends on the group: " + ", ".join(f"{n} {w}" for w, n in counts.items())
            cls = "mixed"
        measured = (measured_text(per_group[0][1]) if len(per_group) == 1 else
                    "; ".join(f"{label}: {c['verdict']}, {measured_text(c)}" for label, c in per_group))
        rows.append(VerdictRow(claim["id"], claim.get("heading") or claim.get("statement") or claim["id"],
                               verdict, paper_value_text(claim), measured, verdict_cls=cls))
    return rows


def _multiverse_measured(claim: dict[str, Any]) -> str:
    """What one paper-sized experiment in an accepted world shows (the paper's estimand)."""
    p = claim.get("pooled") or {}
    if not p:
        return "not measured"
    n = p.get("n")
    if p.get("share_at_margin") is not None:
        text = f"one experiment shows the paper's margin or more with probability {fmt(p['share_at_margin'])}"
        iv = p.get("share_interval")
        return text + (f" {interval(*iv)} (Wilson 95 %)" if iv else "") + f", n = {n} replicates over the accepted worlds"
    pred = p.get("predictive_interval")
    if pred and claim.get("rule") == "proportion":
        return f"one experiment: {pred[0]}-{pred[1]} correct (beta-binomial predictive 95 %), n = {n} replicates"
    if pred:
        return f"one experiment: {interval(*pred)} (predictive 95 %), n = {n} replicates over the accepted worlds"
    return f"{fmt(p.get('mean'))}, n = {n} replicates over the accepted worlds"


def rows_from_multiverse(record: dict[str, Any], headings: dict[str, str] | None = None) -> list[VerdictRow]:
    """The measured claims judged across the accepted worlds of a multiverse (``multiverse.json``):
    the verdict is robust (one verdict in at least the record's robust share of worlds) or depends
    on the world (the deciding knob in the note); measured is the predictive check of one
    paper-sized experiment pooled over the accepted worlds."""
    headings = headings or {}
    rows = []
    for c in record.get("claims", []):
        aw = c.get("across_worlds")
        if not aw:
            continue
        share_text = shares_text(aw)
        if aw.get("robust"):
            verdict, cls = f"robust: {aw['verdict']}", verdict_cell(aw["verdict"]).cls  # the verdict's own colour
        else:
            verdict, cls = "depends on the world", "mixed"
            if aw.get("deciding_knob"):
                share_text += f"; decided by {aw['deciding_knob']}"
        rows.append(VerdictRow(c["id"], headings.get(c["id"]) or c.get("statement") or c["id"], verdict,
                               paper_value_text(c), _multiverse_measured(c),
                               note=f"{aw.get('n_worlds')} worlds: {share_text}", verdict_cls=cls))
    return rows


def _verdict(row: VerdictRow) -> Cell:
    cell = verdict_cell(row.verdict)
    if row.verdict_cls is not None:
        cell.cls = row.verdict_cls
    if row.note:
        cell.text = f"{row.verdict} ({row.note})"
    return cell


def first_screen(rows: Sequence[VerdictRow], *, lead: str, title: str = SECTION_TITLES[FIRST_SCREEN_ID]) -> Section:
    """The section shown above the table of contents: ``lead`` (one sentence of counts) and the
    verdict table of ``rows``."""
    s = Section(FIRST_SCREEN_ID, title)
    s.add(Paragraph(lead, cls="lead"))
    if not rows:
        s.add(Paragraph("No measured claim: nothing here is evidence about the paper (see the summary)."))
        return s
    table = Table(["claim", "verdict", "the paper", "this reproduction: mean [interval] (its kind), n"],
                  [[Cell(r.heading, strong=True), _verdict(r), r.paper, r.measured] for r in rows],
                  caption="The measured claims, the only evidence; every other claim and the reasons are in "
                          "section 1.")
    table.id = FIRST_SCREEN_ID + "-table"
    s.add(table)
    return s
