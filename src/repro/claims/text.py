"""Summaries and Markdown of claim verdicts, and the interpretations they rest on."""
from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

from repro.claims.rules import RULE_DOCS, _ci_text, fmt as _fmt
from repro.claims.vocabulary import CLASS_DOCS, EVIDENCE, EVIDENCE_CLASSES, VERDICTS
from repro.errors import ConfigError

# --------------------------------------------------------------------------- summaries


_SUMMARY_VERDICTS = ("reproduced", "not reproduced", "inconclusive")


def summary_counts(verdicts: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Counts for the summary line: evidence (measured claims) by verdict, the others by class.

    Returns
    -------
    dict
        ``measured``: {verdict: count} over every verdict of :data:`VERDICTS` (measured claims
        only); ``other``: {class: [claim ids]} for the classes that are not evidence.
    """
    measured = {k: 0 for k in VERDICTS}
    other: dict[str, list[str]] = {c: [] for c in EVIDENCE_CLASSES if c != EVIDENCE}
    for v in verdicts:
        if v["class"] == EVIDENCE:
            measured[v["verdict"]] += 1
        else:
            other[v["class"]].append(v["id"])
    return {"measured": measured, "other": other}


def summary_line(verdicts: Sequence[Mapping[str, Any]]) -> str:
    """``measured claims: R reproduced, N not reproduced, I inconclusive`` (+ the other measured
    verdicts when they occur; ``not applicable`` reads "not measured"), then the classes that
    are not evidence, each with its claim ids."""
    c = summary_counts(verdicts)
    m = c["measured"]
    parts = [f"{m[k]} {k}" for k in _SUMMARY_VERDICTS]
    # a measured claim is 'not applicable' only when its metric was not measured
    parts += [f"{m[k]} {'not measured' if k == 'not applicable' else k}"
              for k in VERDICTS if k not in _SUMMARY_VERDICTS and m[k]]
    text = "measured claims: " + ", ".join(parts)
    apart = [f"{len(ids)} {cls} ({', '.join(ids)})" for cls, ids in c["other"].items() if ids]
    if apart:
        text += ". Not evidence: " + "; ".join(apart)
    return text + "."


def claims_markdown(
    verdicts: Sequence[Mapping[str, Any]], *, interpretations: Sequence[Mapping[str, Any]] = ()
) -> str:
    """A Markdown page of claim verdicts (claims.md): summary line, table, rules, interpretations."""
    lines = [
        "| claim | class | paper | reproduced: mean [95 % CI] (n) | verdict | after Holm | reason |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for v in verdicts:
        paper = _fmt(v.get("paper_value"))
        if v.get("paper_interval"):
            paper += f" [{v['paper_interval'][0]:.3f}, {v['paper_interval'][1]:.3f}]"
        if v.get("rule") == "within" and v.get("tolerance") is not None:
            paper += f" +/- {_fmt(v['tolerance'])}"
        low, high = (v.get("ci") or [None, None])[:2]
        rep = _fmt(v.get("mean")) + ("" if low is None else f" {_ci_text(low, high)}") + f" (n={v.get('n', 0)})"
        statement = f"`{v['id']}` {v['statement']} ({v['source']})"
        if v.get("interpretations"):
            statement += " [interpretation: " + ", ".join(v["interpretations"]) + "]"
        holm = "-" if v.get("p_holm") is None else f"{v['verdict_holm']} (p = {v['p_holm']:.3g})"
        cells = [statement, v["class"], paper, rep, f"**{v['verdict']}**", holm, v["reason"]]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    rules = sorted({v["rule"] for v in verdicts})
    text = "# Paper claims vs this reproduction\n\n" + summary_line(verdicts) + "\n\n" + "\n".join(lines) + "\n"
    text += "\n## Rules\n\n" + "\n".join(f"- `{r}`: {RULE_DOCS[r]}" for r in rules) + "\n"
    text += "\n## Evidence classes\n\n" + "\n".join(f"- {c}: {d}" for c, d in CLASS_DOCS.items()) + "\n"
    if interpretations:
        text += "\n" + interpretations_markdown(interpretations)
    return text


# --------------------------------------------------------------------------- interpretations


_INTERPRETATION_FIELDS = ("id", "topic", "paper_says", "source", "our_reading", "alternative")
"""Required fields; ``ablation`` may be null when no experiment can measure the alternative."""


def check_interpretation_refs(
    specs: Iterable[Mapping[str, Any]], interpretations: Sequence[Mapping[str, Any]]
) -> None:
    """Every interpretation has its fields and every claim's ``interpretations`` names one.

    Raises
    ------
    ConfigError
        Naming the interpretation or claim and the missing field or unknown id.
    """
    ids = set()
    for i, item in enumerate(interpretations):
        missing = [f for f in _INTERPRETATION_FIELDS if not item.get(f)]
        if missing:
            raise ConfigError(f"paper.interpretations[{i}] ({item.get('id', '?')}): missing {missing}")
        ids.add(item["id"])
    for spec in specs:
        unknown = [r for r in (spec.get("interpretations") or []) if r not in ids]
        if unknown:
            raise ConfigError(f"claim '{spec.get('id')}': interpretations {unknown} are not in "
                              f"paper.interpretations (known: {sorted(ids)})")


def interpretations_markdown(interpretations: Sequence[Mapping[str, Any]]) -> str:
    """The interpretations section: what the paper says, our reading, the alternative and
    the overrides and ablation that measure the sensitivity (``repro.app.sensitivity``)."""
    out = ["## Interpretations (where the paper is silent or unclear)", ""]
    for item in interpretations:
        alt = item.get("alternative_overrides") or []
        measured = (f"Sensitivity: rerun under `{' '.join(alt)}` (`python -m repro.app.sensitivity RUN_DIR`); "
                    f"ablation `experiment={item['ablation']}`." if alt or item.get("ablation")
                    else "No experiment of this project can measure it.")
        out.append(
            f"- `{item['id']}` ({item['topic']}): the paper ({item['source']}): \"{item['paper_says']}\". "
            f"This project: {item['our_reading']}. Alternative: {item['alternative']}. {measured}"
        )
    return "\n".join(out) + "\n"
