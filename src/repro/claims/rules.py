"""The rules a claim is judged by: one function per rule, its text in :data:`RULE_DOCS`.

Each ``_rule_*`` takes a claim spec and the replicates (one metrics dict each) and returns an
:class:`Outcome`: the measured verdict, whether the rule's check holds, the judged value per
replicate, its mean and 95 % interval and the reason with the numbers. Every interval and test
comes from :mod:`repro.stats`.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from repro import stats
from repro.errors import ConfigError
from repro.variance_axes import AXES as _AXES, axis_share_key

__all__ = ["RULE_DOCS", "RULES", "RULE_FUNCS", "Outcome", "fmt"]

RULE_DOCS: dict[str, str] = {
    "within": "Equivalence on the replicate mean: reproduced when the 95 % t-interval of the mean lies "
    "inside paper +/- tolerance (edges included), not reproduced when it lies entirely outside, "
    "inconclusive otherwise.",
    "greater": "Paired differences metric - compare_to over replicates: reproduced when the 95 % t-interval "
    "of the mean difference lies above 0, contradicted when below 0, otherwise no detectable difference "
    "(with the standardised effect d_z = mean / sd and the two-sided Wilcoxon signed-rank p).",
    "proportion": "A count of the paper (e.g. 48 of 50) against the reproduction's pooled successes / trials "
    "over replicates: reproduced when the paper's count lies inside the reproduction's 95 % predictive "
    "interval for the paper's number of trials (beta-binomial, Jeffreys prior) and Fisher's exact test "
    "does not separate the two (p >= 0.05); not reproduced when both separate them (the reason says "
    "whether the reproduction is better or worse than the paper); inconclusive when they disagree.",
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
    "realtime_budget": "The paper's own numbers: seconds_per_frame x frames is the processing time of one "
    "clip; it fits 'real time' only if it does not exceed clip_seconds. No measurement involved.",
}

RULES = tuple(RULE_DOCS)

_FISHER_ALPHA = 0.05

# --------------------------------------------------------------------------- formatting


def fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    return str(v)


def _ci_text(low: float | None, high: float | None) -> str:
    return "no interval" if low is None or high is None else f"[{low:.4g}, {high:.4g}]"


def _num(v: Any) -> float | None:
    """A replicate value as float, ``None`` when absent or not finite."""
    if v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


# --------------------------------------------------------------------------- rules


class Outcome(dict):
    """What a rule found: ``verdict`` (measured reading), ``check`` (holds / fails / ...),
    ``values`` (judged quantity per replicate), ``mean``, ``ci``, ``n``, ``reason``, ``details``."""


def _values(replicates: Sequence[Mapping[str, Any]], key: str) -> list[float | None]:
    return [_num(r.get(key)) for r in replicates]


def _present(values: Sequence[float | None]) -> list[float]:
    return [v for v in values if v is not None]


def _mean_ci(values: Sequence[float | None], metric: str) -> stats.MeanInterval:
    return stats.mean_interval(values, bounds=stats.metric_bounds(metric))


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
    reason = (f"mean {fmt(m.mean)}, 95 % CI {_ci_text(m.low, m.high)} over n={m.n}: {where} "
              f"paper {fmt(paper)} +/- {fmt(tol)} = [{lo_edge:.4g}, {hi_edge:.4g}]")
    check = "holds" if m.mean is not None and lo_edge <= m.mean <= hi_edge else "fails"
    return Outcome(verdict=verdict, check=check, values=values, mean=m.mean, ci=[m.low, m.high], n=m.n,
                    reason=reason, details={"sd": m.sd})


def _rule_greater(spec, replicates) -> Outcome:
    metric, other = spec["metric"], spec["compare_to"]
    a, b = _values(replicates, metric), _values(replicates, other)
    d = stats.paired_difference(a, b)
    diffs = [None if x is None or y is None else x - y for x, y in zip(a, b)]
    if d.low is None:
        verdict = "inconclusive"
    elif d.low > 0:
        verdict = "reproduced"
    elif d.high < 0:
        verdict = "contradicted"
    else:
        verdict = "no detectable difference"
    reason = (f"{metric} - {other}: mean {fmt(d.mean)}, 95 % CI {_ci_text(d.low, d.high)} over n={d.n} "
              f"(higher in {d.n_positive}/{d.n}, lower in {d.n_negative}, {d.n_ties} ties; "
              f"d_z = {fmt(d.effect_size)}, Wilcoxon p = {fmt(d.p_value)})")
    check = "holds" if d.mean is not None and d.mean > 0 else "fails"
    return Outcome(verdict=verdict, check=check, values=diffs, mean=d.mean, ci=[d.low, d.high], n=d.n,
                    reason=reason, details={"paired_difference": d.to_dict(), "compare_values": b})


def _rule_proportion(spec, replicates) -> Outcome:
    k_paper, n_paper = int(spec["paper_successes"]), int(spec["paper_trials"])
    k_key, n_key = spec["successes_metric"], spec["trials_metric"]
    ks, ns = _values(replicates, k_key), _values(replicates, n_key)
    pairs = [(int(k), int(n)) for k, n in zip(ks, ns) if k is not None and n is not None and n > 0]
    rates = [k / n if (k is not None and n) else None for k, n in zip(ks, ns)]
    m = stats.mean_interval(rates, bounds=(0.0, 1.0))
    if not pairs:
        return Outcome(verdict="inconclusive", check="not measured", values=rates, mean=None, ci=[None, None],
                        n=0, reason=f"no '{k_key}' / '{n_key}' in any replicate", details={})
    k, n = sum(p[0] for p in pairs), sum(p[1] for p in pairs)
    pred_lo, pred_hi = stats.binomial_predictive_interval(k, n, n_paper)
    p = stats.fisher_two_proportions(k_paper, n_paper, k, n)
    inside = pred_lo <= k_paper <= pred_hi
    same = p >= _FISHER_ALPHA
    rate, paper_rate = k / n, k_paper / n_paper
    direction = "better" if rate > paper_rate else "worse"
    if inside and same:
        verdict = "reproduced"
        tail = "consistent"
    elif not inside and not same:
        verdict = "not reproduced"
        tail = f"the reproduction is significantly {direction} than the paper"
    else:
        verdict = "inconclusive"
        tail = "the predictive interval and Fisher's test disagree"
    ci = stats.proportion_interval(k, n)
    reason = (f"pooled {k}/{n} = {rate:.4f} (Wilson {_ci_text(*ci)}) over {len(pairs)} replicate(s); "
              f"95 % predictive interval for {n_paper} tests [{pred_lo}, {pred_hi}] "
              f"{'contains' if inside else 'excludes'} the paper's {k_paper}; Fisher's exact p = {p:.3g} "
              f"vs {k_paper}/{n_paper}: {tail}")
    return Outcome(verdict=verdict, check="holds" if inside else "fails", values=rates, mean=m.mean,
                    ci=[m.low, m.high], n=len(pairs), reason=reason,
                    details={"pooled_successes": k, "pooled_trials": n, "pooled_ci": list(ci),
                             "predictive_interval": [pred_lo, pred_hi], "fisher_p": p,
                             "reproduction_better": bool(not same and rate > paper_rate)})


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


RULE_FUNCS = {
    "within": _rule_within,
    "greater": _rule_greater,
    "proportion": _rule_proportion,
    "at_least": lambda s, r: _rule_bound(s, r, upper=False),
    "at_most": lambda s, r: _rule_bound(s, r, upper=True),
    "equals": _rule_equals,
    "all_true": _rule_all_true,
    "dominant_axes": _rule_dominant_axes,
    "realtime_budget": _rule_realtime_budget,
}
assert set(RULE_FUNCS) == set(RULE_DOCS), "every rule is documented"

