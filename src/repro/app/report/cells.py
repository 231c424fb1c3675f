"""What every section of the report shares: section titles, verdict cells, claim and metric formatting."""
from __future__ import annotations

from repro.app.report.document import Cell, fmt, interval
from repro.app.report.load import RunData


SECTION_TITLES = {
    "verdicts": "Verdicts at a glance",
    "summary": "Summary: the paper's claims",
    "tables": "The paper's tables, re-made",
    "figures": "Figures",
    "robot": "Robot execution",
    "notes": "Reviewer notes (computed by the run)",
    "interpretations": "Interpretations: readings of this project where the paper is silent",
    "provenance": "Provenance",
}


VERDICT_CLASS = {"reproduced": "ok", "not reproduced": "bad", "contradicted": "bad", "inconclusive": "mixed",
                 "no detectable difference": "mixed", "not applicable": "na", "consistent": "ok",
                 "inconsistent": "bad", "supported": "ok", "equivalent": "mixed", "not robust": "mixed"}


def verdict_cell(verdict: str) -> Cell:
    cls = VERDICT_CLASS.get(verdict, "mixed" if verdict.startswith("mixed") else None)
    return Cell(verdict, cls=cls, strong=True)


def paper_text(claim: dict) -> str:
    v = claim.get("paper_value")
    # Counts (80 videos, 150 frames) come from YAML as floats; show them as the integers they are.
    value = fmt(int(v) if claim.get("rule") == "equals" and isinstance(v, float) and v.is_integer() else v)
    iv = claim.get("paper_interval")
    if iv:
        value += " " + interval(*iv)
    if claim.get("rule") == "within" and claim.get("tolerance") is not None:
        value += f" (tol. {fmt(claim['tolerance'], 3)})"
    return value


def reproduced_text(claim: dict) -> str:
    value = fmt(claim.get("reproduced"))
    iv = claim.get("reproduced_interval")
    if iv:
        value += " " + interval(*iv)
    return value


def percent(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.1f} %"


def _metric(run: RunData, key: str):
    return run.results["metrics"].get(key)


def accuracy_text(run: RunData, prefix: str, split: str) -> str:
    m = run.results["metrics"]
    a = m.get(f"{prefix}accuracy_{split}")
    if a is None:
        return "-"
    return f"{fmt(a, 3)} {interval(m.get(f'{prefix}accuracy_{split}_ci_low'), m.get(f'{prefix}accuracy_{split}_ci_high'))}".strip()


def undefined_reason(run: RunData, key: str) -> str:
    return run.results.get("undefined", {}).get(key, "")
