"""The paper's claims beside what was reproduced.

Claims are declared in ``conf/paper/claims.yaml`` (id, statement, source, the metric that
answers it, a comparison rule and tolerance). :func:`evaluate_claims` gives each a verdict:

* ``reproduced`` -- the rule holds;
* ``not reproduced`` -- it does not;
* ``not applicable`` -- the metric was not measured in this run (e.g. detection time needs the
  video path) or is undefined; the reason says which.
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping

__all__ = ["VERDICTS", "evaluate_claims", "claims_markdown"]

VERDICTS = ("reproduced", "not reproduced", "not applicable")


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _judge(spec: Mapping[str, Any], metrics: Mapping[str, Any], undefined: Mapping[str, str]):
    key = spec["metric"]
    value = metrics.get(key)
    if value is None:
        reason = undefined.get(key) or f"'{key}' was not measured in this run"
        if spec.get("note"):
            reason += f" ({spec['note']})"
        return "not applicable", None, None, reason
    rule, paper = spec["rule"], spec.get("paper_value")
    if rule == "within":
        diff = abs(value - paper)
        ok = diff <= spec["tolerance"]
        return ok, value, None, f"|{_fmt(value)} - {_fmt(paper)}| = {diff:.4f} {'<=' if ok else '>'} {spec['tolerance']}"
    if rule == "at_most":
        ok = value <= paper
        return ok, value, None, f"{_fmt(value)} {'<=' if ok else '>'} {_fmt(paper)}"
    if rule == "at_least":
        ok = value >= paper
        return ok, value, None, f"{_fmt(value)} {'>=' if ok else '<'} {_fmt(paper)}"
    if rule == "equals":
        ok = value == paper
        return ok, value, None, f"{_fmt(value)} {'==' if ok else '!='} {_fmt(paper)}"
    if rule == "greater":
        other_key = spec["compare_to"]
        other = metrics.get(other_key)
        if other is None:
            return "not applicable", value, None, undefined.get(other_key) or f"'{other_key}' was not measured"
        ok = value > other
        return ok, value, None, f"{key} {_fmt(value)} {'>' if ok else '<='} {other_key} {_fmt(other)}"
    if rule == "interval_overlap":
        low, high = metrics.get(f"{key}_ci_low"), metrics.get(f"{key}_ci_high")
        p_low, p_high = spec["paper_interval"]
        if low is None or high is None:
            return "not applicable", value, None, f"no interval for '{key}'"
        ok = low <= p_high and p_low <= high
        return ok, value, [low, high], (
            f"95% interval [{low:.3f}, {high:.3f}] {'overlaps' if ok else 'does not overlap'} "
            f"the paper's [{p_low:.3f}, {p_high:.3f}]"
        )
    raise ValueError(f"claim '{spec['id']}': unknown rule '{rule}'")


def evaluate_claims(
    specs: Iterable[Mapping[str, Any]],
    metrics: Mapping[str, Any],
    *,
    undefined: Mapping[str, str] | None = None,
    calibrated: Iterable[str] = (),
) -> list[dict[str, Any]]:
    """Verdict of every claim.

    Parameters
    ----------
    specs : iterable of mappings
        Claim specifications (the fields of ``conf/paper/claims.yaml``).
    metrics : mapping
        The run's scalar metrics; ``None`` or absent means not measured.
    undefined : mapping, optional
        Reasons why a metric is undefined (copied into the verdict).
    calibrated : iterable of str
        Claim ids whose metric was used to calibrate the data (so agreement is by construction).

    Returns
    -------
    list of dict
        ``id, statement, source, metric, rule, paper_value, paper_interval, reproduced,
        reproduced_interval, verdict, reason, status`` per claim; ``status`` is
        ``calibrated`` or ``out-of-sample``.
    """
    undefined = dict(undefined or {})
    calibrated = set(calibrated)
    out = []
    for spec in specs:
        ok, value, interval, reason = _judge(spec, metrics, undefined)
        verdict = ok if isinstance(ok, str) else ("reproduced" if ok else "not reproduced")
        if spec.get("note") and verdict != "not applicable":  # (not applicable already says it)
            reason = f"{reason} ({spec['note']})"
        out.append(
            {
                "id": spec["id"],
                "statement": spec.get("statement", ""),
                "source": spec.get("source", ""),
                "metric": spec["metric"],
                "rule": spec["rule"],
                "paper_value": spec.get("paper_value"),
                "paper_interval": spec.get("paper_interval"),
                "tolerance": spec.get("tolerance"),
                "reproduced": value,
                "reproduced_interval": interval,
                "verdict": verdict,
                "reason": reason,
                "status": "calibrated" if spec["id"] in calibrated else "out-of-sample",
            }
        )
    return out


def claims_markdown(verdicts: list[dict[str, Any]]) -> str:
    """A Markdown table of claim verdicts (claims.md)."""
    lines = [
        "| claim | paper | reproduced | verdict | status | reason |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for v in verdicts:
        paper = _fmt(v["paper_value"]) if v["paper_interval"] is None else (
            f"{_fmt(v['paper_value'])} [{v['paper_interval'][0]:.3f}, {v['paper_interval'][1]:.3f}]"
        )
        rep = _fmt(v["reproduced"])
        if v["reproduced_interval"]:
            lo, hi = v["reproduced_interval"]
            rep += f" [{lo:.3f}, {hi:.3f}]"
        cells = [f"`{v['id']}` {v['statement']} ({v['source']})", paper, rep, f"**{v['verdict']}**", v["status"], v["reason"]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    counts = {k: sum(v["verdict"] == k for v in verdicts) for k in VERDICTS}
    summary = ", ".join(f"{n} {k}" for k, n in counts.items())
    return "# Paper claims vs this run\n\n" + summary + "\n\n" + "\n".join(lines) + "\n"
