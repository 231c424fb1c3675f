"""The rules a claim is judged by: one function per rule, its text in :data:`RULE_DOCS`.

Each ``_rule_*`` takes a claim spec and the replicates (one metrics dict each) and returns an
:class:`Outcome`: the measured verdict, whether the rule's check holds, the judged value per
replicate, its mean and 95 % interval and the reason with the numbers. Every interval comes from
:mod:`repro.evaluation.stats`.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np

from repro.evaluation import stats
from repro.claims.estimands import ESTIMAND_DOCS, RULES as _ESTIMAND_RULES
from repro.claims.outcome import Outcome, _ci_text, _mean_ci, _num, _present, _values, fmt
from repro.errors import ConfigError
from repro.evaluation.variance_axes import AXES as _AXES, axis_share_key

__all__ = ["CI_KINDS", "IntervalKind", "RULE_DOCS", "RULES", "RULE_FUNCS", "Outcome", "fmt"]

RULE_DOCS: dict[str, str] = {
    "within": "Equivalence of the replicate mean (the world's mean, not one experiment: use `predictive` "
    "for a paper's value): reproduced when the 95 % t-interval of the mean lies inside paper +/- tolerance "
    "(edges included; TOST at 0.025 a side), not reproduced when it lies entirely outside, inconclusive "
    "otherwise; the check of a claim that is not evidence reads the mean.",
    "at_least": "Measured: reproduced when the 95 % interval of the mean lies at or above paper - tolerance, "
    "not reproduced when entirely below, inconclusive otherwise. Other classes: the mean is checked.",
    "at_most": "Measured: reproduced when the 95 % interval of the mean lies at or below paper + tolerance, "
    "not reproduced when entirely above, inconclusive otherwise. Other classes: the mean is checked.",
    "equals": "Every replicate's value equals the paper's (counts set by the configuration).",
    "all_true": "A property the paper states always holds (e.g. EM converges): reproduced when it holds in "
    "every replicate, not reproduced when it fails in any (with the Wilson 95 % interval of the rate).",
    "dominant_axes": "Share of each axis in a gesture's landmark variance (axis_share_<gesture>_<axis>, "
    "renormalised over the axes in `among`). Margin per replicate: min share of the dominant axes minus "
    "max share of the others; when every axis of `among` is named dominant ('movement in all of x-y-z'), "
    "min share minus half the equal share 1/(2 m). Reproduced when the 95 % interval of the mean margin "
    "lies above 0, not reproduced when below, inconclusive otherwise.",
    "rate_at_least": "A success rate whose trials are the replicates (e.g. robot episodes): successes and trials "
    "pooled over every replicate; reproduced when the Wilson 95 % interval of the pooled rate lies at or above "
    "paper - tolerance, not reproduced when it lies entirely below, inconclusive otherwise (too few trials to "
    "tell).",
    "paper_rate_range": "The paper's own numbers: a stated rate range (range_low-range_high) against the one "
    "count it gives (successes of trials): one count makes one rate, so the range is consistent with it only "
    "when both ends equal successes / trials. No measurement involved.",
    "realtime_budget": "The paper's own numbers: seconds_per_frame x frames is the processing time of one "
    "clip; it fits 'real time' only if it does not exceed clip_seconds. No measurement involved.",
}


# --------------------------------------------------------------------------- rules


def _interval_verdict(low, high, *, inside, outside) -> str:
    if low is None or high is None:
        return "inconclusive"
    if inside(low, high):
        return "reproduced"
    if outside(low, high):
        return "not reproduced"
    return "inconclusive"


def _rule_within(spec, replicates) -> Outcome:
    metric, paper, tol = spec["metric"], float(spec["paper_value"]), float(spec.get("tolerance") or 0.0)
    values = _values(replicates, metric)
    m = _mean_ci(values, metric)
    lo_edge, hi_edge = paper - tol, paper + tol
    verdict = _interval_verdict(
        m.low, m.high,
        inside=lambda lo, hi: lo >= lo_edge and hi <= hi_edge,
        outside=lambda lo, hi: hi < lo_edge or lo > hi_edge,
    )
    where = ("no interval to compare" if m.low is None
             else {"reproduced": "inside", "not reproduced": "outside"}.get(verdict, "straddles an edge of"))
    check = "holds" if m.mean is not None and lo_edge <= m.mean <= hi_edge else "fails"
    reason = (f"mean {fmt(m.mean)} ({'inside' if check == 'holds' else 'outside'} the band), 95 % CI "
              f"{_ci_text(m.low, m.high)} over n={m.n}: {where} paper {fmt(paper)} +/- {fmt(tol)} = "
              f"[{lo_edge:.4g}, {hi_edge:.4g}]")
    return Outcome(verdict=verdict, check=check, values=values, mean=m.mean, ci=[m.low, m.high], n=m.n,
                    reason=reason, details={"sd": m.sd})


def _rule_bound(spec, replicates, *, upper: bool) -> Outcome:
    metric, paper, tol = spec["metric"], float(spec["paper_value"]), float(spec.get("tolerance") or 0.0)
    values = _values(replicates, metric)
    m = _mean_ci(values, metric)
    edge = paper + tol if upper else paper - tol
    if upper:
        verdict = _interval_verdict(m.low, m.high, inside=lambda lo, hi: hi <= edge, outside=lambda lo, hi: lo > edge)
        ok = m.mean is not None and m.mean <= edge
    else:
        verdict = _interval_verdict(m.low, m.high, inside=lambda lo, hi: lo >= edge, outside=lambda lo, hi: hi < edge)
        ok = m.mean is not None and m.mean >= edge
    op = ("<=" if ok else ">") if upper else (">=" if ok else "<")
    edge_text = fmt(edge) if not tol else f"{fmt(edge)} (paper {fmt(paper)} {'+' if upper else '-'} {fmt(tol)})"
    reason = f"mean {fmt(m.mean)} {op} {edge_text}; 95 % CI {_ci_text(m.low, m.high)} over n={m.n}"
    return Outcome(verdict=verdict, check="holds" if ok else "fails", values=values, mean=m.mean,
                    ci=[m.low, m.high], n=m.n, reason=reason, details={"sd": m.sd})


def _rule_equals(spec, replicates) -> Outcome:
    metric, paper = spec["metric"], spec["paper_value"]
    values = _values(replicates, metric)
    present = _present(values)
    bad = [v for v in present if v != float(paper)]
    ok = bool(present) and not bad
    reason = (f"all {len(present)} replicate(s) equal {fmt(paper)}" if ok
              else f"{len(bad)} of {len(present)} replicate(s) differ from {fmt(paper)} (e.g. {fmt(bad[0])})")
    mean = float(np.mean(present)) if present else None
    return Outcome(verdict="reproduced" if ok else "not reproduced", check="holds" if ok else "fails",
                    values=values, mean=mean, ci=[None, None], n=len(present), reason=reason, details={})


def _rule_all_true(spec, replicates) -> Outcome:
    metric = spec["metric"]
    values = _values(replicates, metric)
    present = _present(values)
    k, n = sum(v != 0 for v in present), len(present)
    low, high = stats.proportion_interval(k, n)
    ok = n > 0 and k == n
    reason = f"holds in {k}/{n} replicate(s) (Wilson 95 % {_ci_text(low, high)})"
    return Outcome(verdict="reproduced" if ok else "not reproduced", check="holds" if ok else "fails",
                    values=values, mean=(k / n if n else None), ci=[low, high], n=n, reason=reason, details={})


def _rule_dominant_axes(spec, replicates) -> Outcome:
    gesture, prefix = str(spec["gesture"]), spec["metric"]
    axes = [str(a) for a in spec["axes"]]
    among = [str(a) for a in (spec.get("among") or _AXES)]
    keys = {a: axis_share_key(prefix, gesture, a) for a in among}
    margins: list[float | None] = []
    for rep in replicates:
        shares = {a: _num(rep.get(k)) for a, k in keys.items()}
        total = sum(v for v in shares.values() if v is not None)
        if any(v is None for v in shares.values()) or total <= 0:
            margins.append(None)
            continue
        s = {a: v / total for a, v in shares.items()}
        rest = [s[a] for a in among if a not in axes]
        margin = min(s[a] for a in axes) - (max(rest) if rest else 1.0 / (2 * len(among)))
        margins.append(margin)
    m = stats.mean_interval(margins)
    verdict = _interval_verdict(m.low, m.high, inside=lambda lo, hi: lo > 0, outside=lambda lo, hi: hi < 0)
    others = [a for a in among if a not in axes]
    what = (f"min share of {'-'.join(axes)} minus max of {'-'.join(others)}" if others
            else f"min share of {'-'.join(axes)} minus 1/(2*{len(among)})")
    reason = f"{gesture}: margin ({what}) mean {fmt(m.mean)}, 95 % CI {_ci_text(m.low, m.high)} over n={m.n}"
    check = "holds" if m.mean is not None and m.mean > 0 else "fails"
    return Outcome(verdict=verdict, check=check, values=margins, mean=m.mean, ci=[m.low, m.high], n=m.n,
                    reason=reason, details={"metrics": list(keys.values())})


def _rule_rate_at_least(spec, replicates) -> Outcome:
    k_key, n_key = spec["successes_metric"], spec["trials_metric"]
    edge = float(spec["paper_value"]) - float(spec.get("tolerance") or 0.0)
    pairs = [(int(k), int(n)) for k, n in zip(_values(replicates, k_key), _values(replicates, n_key))
             if k is not None and n is not None and n > 0]
    if not pairs:
        return Outcome(verdict="inconclusive", check="not measured", values=[], mean=None, ci=[None, None], n=0,
                       reason=f"no '{k_key}' / '{n_key}' in any replicate", details={})
    k, n = sum(p[0] for p in pairs), sum(p[1] for p in pairs)
    low, high = stats.proportion_interval(k, n)
    verdict = _interval_verdict(low, high, inside=lambda lo, hi: lo >= edge, outside=lambda lo, hi: hi < edge)
    reason = (f"pooled {k}/{n} = {k / n:.4g}, Wilson 95 % {_ci_text(low, high)} vs paper - tolerance = {edge:.4g}"
              + ("" if verdict != "inconclusive" else f": {n} trials cannot tell"))
    return Outcome(verdict=verdict, check="holds" if k / n >= edge else "fails", values=[p[0] / p[1] for p in pairs],
                   mean=k / n, ci=[low, high], n=n, reason=reason, details={"successes": k, "trials": n})


def _rule_paper_rate_range(spec, replicates) -> Outcome:
    numbers = spec["paper_numbers"]
    missing = [k for k in ("range_low", "range_high", "successes", "trials") if k not in numbers]
    if missing:
        raise ConfigError(f"claim '{spec.get('id')}': rule 'paper_rate_range' needs paper_numbers {missing}")
    low, high = float(numbers["range_low"]), float(numbers["range_high"])
    k, n = int(numbers["successes"]), int(numbers["trials"])
    rate = k / n
    ok = math.isclose(low, rate) and math.isclose(high, rate)
    ends = [f"{100 * e:.4g} % = {e * n:.4g}/{n}" for e in (low, high)]
    reason = (f"the range {100 * low:.4g}-{100 * high:.4g} % ({ends[0]} to {ends[1]}) against the one count "
              f"{k}/{n} = {100 * rate:.4g} %: " + ("the same rate" if ok else
              "one count gives one rate, so the range's other end has no stated count"))
    return Outcome(verdict="not applicable", check="consistent" if ok else "inconsistent", values=[],
                   mean=rate, ci=[None, None], n=0, reason=reason,
                   details={"range": [low, high], "count": [k, n]})


def _rule_realtime_budget(spec, replicates) -> Outcome:
    numbers = spec["paper_numbers"]
    missing = [k for k in ("seconds_per_frame", "frames", "clip_seconds") if k not in numbers]
    if missing:
        raise ConfigError(f"claim '{spec.get('id')}': rule 'realtime_budget' needs paper_numbers {missing}")
    spf, frames, clip = (float(numbers[k]) for k in ("seconds_per_frame", "frames", "clip_seconds"))
    processing = spf * frames
    ok = processing <= clip
    reason = (f"{fmt(spf)} s/frame x {fmt(frames)} frames = {processing:.4g} s of detection for a "
              f"{fmt(clip)} s clip ({processing / clip:.3g}x the clip's duration): "
              f"{'fits' if ok else 'does not fit'} real time")
    return Outcome(verdict="not applicable", check="consistent" if ok else "inconsistent", values=[],
                    mean=processing, ci=[None, None], n=0, reason=reason,
                    details={"processing_s": processing, "clip_s": clip})


RULE_DOCS = {**RULE_DOCS, **ESTIMAND_DOCS}
RULES = tuple(RULE_DOCS)

RULE_FUNCS = {
    "within": _rule_within,
    **_ESTIMAND_RULES,
    "at_least": lambda s, r: _rule_bound(s, r, upper=False),
    "at_most": lambda s, r: _rule_bound(s, r, upper=True),
    "equals": _rule_equals,
    "all_true": _rule_all_true,
    "dominant_axes": _rule_dominant_axes,
    "rate_at_least": _rule_rate_at_least,
    "paper_rate_range": _rule_paper_rate_range,
    "realtime_budget": _rule_realtime_budget,
}
assert set(RULE_FUNCS) == set(RULE_DOCS), "every rule is documented"


class IntervalKind(NamedTuple):
    """What a claim record's ``ci`` is (``kind``; ``None``: the rule gives none) and what its
    ``n`` counts (``n_of``)."""

    kind: str | None
    n_of: str


CI_KINDS: dict[str, IntervalKind] = {
    "within": IntervalKind("Student-t 95 % of the mean", "replicates"),
    "at_least": IntervalKind("Student-t 95 % of the mean", "replicates"),
    "at_most": IntervalKind("Student-t 95 % of the mean", "replicates"),
    "predictive": IntervalKind("Student-t 95 % of the mean", "replicates"),
    "dominant_axes": IntervalKind("Student-t 95 % of the mean margin", "replicates"),
    "greater": IntervalKind("Student-t 95 % of the mean paired difference", "replicates"),
    "proportion": IntervalKind("Student-t 95 % of the mean per-replicate rate", "replicates"),
    "all_true": IntervalKind("Wilson 95 % of the rate", "replicates"),
    "rate_at_least": IntervalKind("Wilson 95 % of the pooled rate", "trials"),
    "equals": IntervalKind(None, "replicates"),
    "paper_rate_range": IntervalKind(None, "the paper's numbers"),
    "realtime_budget": IntervalKind(None, "the paper's numbers"),
}
"""The interval each rule's ``_rule_*`` puts in ``ci`` (from :mod:`repro.evaluation.stats`), as the report labels it."""
assert set(CI_KINDS) == set(RULE_FUNCS), "every rule says what its interval is"

