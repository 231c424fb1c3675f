"""The paper's claims judged against a reproduction: a distribution over replicates.

Claims are declared in ``conf/paper/claims.yaml`` (id, statement, source, the metric that
answers it, a rule, and an *evidence class*); the readings this project makes where the paper
is silent are in ``conf/paper/interpretations.yaml`` and claims that rest on one name it.

A reproduction is a set of replicates (seeds, or several imported recordings): each is one
run's metrics dict, and :func:`judge_claims` gives every claim a verdict from their
distribution. Every interval and test comes from :mod:`repro.stats`.

Evidence classes (:data:`CLASS_DOCS`)
-------------------------------------
Only ``measured`` claims are evidence; the others are listed apart and their verdict is
``not applicable`` (their rule is still checked, in the ``check`` field, so a broken
configuration shows). A claim named in ``calibrated`` (the data preset's
``calibrated_claims``) is ``calibrated`` for that run whatever its declared class; a claim with
``evidence_by_source`` takes its class from the data source (the axis claims hold by
construction on synthetic data and are evidence only on imported or real data).

Rules (:data:`RULE_DOCS`)
-------------------------
Each rule's text in :data:`RULE_DOCS` is what the report shows; the functions ``_rule_*``
implement it. Below ``min_replicates`` replicates (spec value, else the caller's default
:data:`DEFAULT_MIN_REPLICATES`) a measured claim is ``inconclusive``: one seed never decides.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from repro import stats
from repro.errors import ConfigError
from repro.variance_axes import AXES as _AXES, axis_share_key

__all__ = [
    "VERDICTS",
    "EVIDENCE_CLASSES",
    "EVIDENCE",
    "RULES",
    "RULE_DOCS",
    "CLASS_DOCS",
    "DEFAULT_MIN_REPLICATES",
    "evidence_class",
    "judge_claims",
    "evaluate_claims",
    "summary_counts",
    "summary_line",
    "claims_markdown",
    "check_interpretation_refs",
    "interpretations_markdown",
]

VERDICTS = (
    "reproduced",
    "not reproduced",
    "inconclusive",
    "no detectable difference",
    "contradicted",
    "not applicable",
)
"""Every verdict a claim can get."""

EVIDENCE = "measured"
"""The one evidence class: out-of-sample measurement."""

EVIDENCE_CLASSES = (EVIDENCE, "by construction", "calibrated", "not comparable", "paper inconsistency")

CLASS_DOCS: dict[str, str] = {
    "measured": "out-of-sample evidence: measured on data that were not tuned to it; the only class counted",
    "by construction": "set by the configuration (dataset sizes, or what the synthetic generator is "
    "programmed to do): agreement says nothing about the paper",
    "calibrated": "the data were tuned to hit this value (the data preset's calibrated_claims): never evidence",
    "not comparable": "measured with another detector or on other hardware than the paper's",
    "paper inconsistency": "the paper contradicts itself or its own arithmetic; decided from the paper's numbers",
}

DEFAULT_MIN_REPLICATES = 5
"""Fewest replicates that may decide a measured claim (below: ``inconclusive``)."""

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


def _fmt(v: Any) -> str:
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


# --------------------------------------------------------------------------- classes


def evidence_class(
    spec: Mapping[str, Any], *, calibrated: Iterable[str] = (), data_source: str | None = None
) -> str:
    """The evidence class of a claim in this run.

    Parameters
    ----------
    spec : mapping
        Claim specification (``evidence``, optional ``evidence_by_source``).
    calibrated : iterable of str
        Claim ids the data preset was tuned to (``data.calibrated_claims``): these are
        ``calibrated`` whatever their declared class.
    data_source : str, optional
        ``data.source`` of the run (``synthetic``, ``landmarks``, ``video``). When it is not
        given and the class depends on it, the least evidential declared class is used, so an
        unknown source never turns a claim into evidence.

    Returns
    -------
    str
        One of :data:`EVIDENCE_CLASSES`.
    """
    cid = spec.get("id", "?")
    if cid in set(calibrated):
        return "calibrated"
    declared = _class_name(spec.get("evidence") or EVIDENCE)
    by_source = {str(k): _class_name(v) for k, v in (spec.get("evidence_by_source") or {}).items()}
    for value in (declared, *by_source.values()):
        if value not in EVIDENCE_CLASSES:
            raise ConfigError(f"claim '{cid}': evidence '{value}' is not one of {list(EVIDENCE_CLASSES)}")
    if by_source:
        if data_source is None:
            non_evidence = [v for v in by_source.values() if v != EVIDENCE]
            return non_evidence[0] if non_evidence else declared
        return by_source.get(str(_enum_value(data_source)), declared)
    return declared


def _class_name(v: Any) -> str:
    """An evidence class as :data:`EVIDENCE_CLASSES` spells it (YAML writes the enum names,
    ``by_construction``; structured configs give enum members)."""
    return str(_enum_value(v)).replace("_", " ")


def _enum_value(v: Any) -> Any:
    """Enum members (structured configs) as their value; anything else unchanged."""
    return getattr(v, "value", v)


# --------------------------------------------------------------------------- rules


class _Outcome(dict):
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


def _rule_within(spec, replicates) -> _Outcome:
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
    reason = (f"mean {_fmt(m.mean)}, 95 % CI {_ci_text(m.low, m.high)} over n={m.n}: {where} "
              f"paper {_fmt(paper)} +/- {_fmt(tol)} = [{lo_edge:.4g}, {hi_edge:.4g}]")
    check = "holds" if m.mean is not None and lo_edge <= m.mean <= hi_edge else "fails"
    return _Outcome(verdict=verdict, check=check, values=values, mean=m.mean, ci=[m.low, m.high], n=m.n,
                    reason=reason, details={"sd": m.sd})


def _rule_greater(spec, replicates) -> _Outcome:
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
    reason = (f"{metric} - {other}: mean {_fmt(d.mean)}, 95 % CI {_ci_text(d.low, d.high)} over n={d.n} "
              f"(higher in {d.n_positive}/{d.n}, lower in {d.n_negative}, {d.n_ties} ties; "
              f"d_z = {_fmt(d.effect_size)}, Wilcoxon p = {_fmt(d.p_value)})")
    check = "holds" if d.mean is not None and d.mean > 0 else "fails"
    return _Outcome(verdict=verdict, check=check, values=diffs, mean=d.mean, ci=[d.low, d.high], n=d.n,
                    reason=reason, details={"paired_difference": d.to_dict(), "compare_values": b})


def _rule_proportion(spec, replicates) -> _Outcome:
    k_paper, n_paper = int(spec["paper_successes"]), int(spec["paper_trials"])
    k_key, n_key = spec["successes_metric"], spec["trials_metric"]
    ks, ns = _values(replicates, k_key), _values(replicates, n_key)
    pairs = [(int(k), int(n)) for k, n in zip(ks, ns) if k is not None and n is not None and n > 0]
    rates = [k / n if (k is not None and n) else None for k, n in zip(ks, ns)]
    m = stats.mean_interval(rates, bounds=(0.0, 1.0))
    if not pairs:
        return _Outcome(verdict="inconclusive", check="not measured", values=rates, mean=None, ci=[None, None],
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
    return _Outcome(verdict=verdict, check="holds" if inside else "fails", values=rates, mean=m.mean,
                    ci=[m.low, m.high], n=len(pairs), reason=reason,
                    details={"pooled_successes": k, "pooled_trials": n, "pooled_ci": list(ci),
                             "predictive_interval": [pred_lo, pred_hi], "fisher_p": p,
                             "reproduction_better": bool(not same and rate > paper_rate)})


def _rule_bound(spec, replicates, *, upper: bool) -> _Outcome:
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
    edge_text = _fmt(edge) if not tol else f"{_fmt(edge)} (paper {_fmt(paper)} {'+' if upper else '-'} {_fmt(tol)})"
    reason = f"mean {_fmt(m.mean)} {op} {edge_text}; 95 % CI {_ci_text(m.low, m.high)} over n={m.n}"
    return _Outcome(verdict=verdict, check="holds" if ok else "fails", values=values, mean=m.mean,
                    ci=[m.low, m.high], n=m.n, reason=reason, details={"sd": m.sd})


def _rule_equals(spec, replicates) -> _Outcome:
    metric, paper = spec["metric"], spec["paper_value"]
    values = _values(replicates, metric)
    present = _present(values)
    bad = [v for v in present if v != float(paper)]
    ok = bool(present) and not bad
    reason = (f"all {len(present)} replicate(s) equal {_fmt(paper)}" if ok
              else f"{len(bad)} of {len(present)} replicate(s) differ from {_fmt(paper)} (e.g. {_fmt(bad[0])})")
    mean = float(np.mean(present)) if present else None
    return _Outcome(verdict="reproduced" if ok else "not reproduced", check="holds" if ok else "fails",
                    values=values, mean=mean, ci=[None, None], n=len(present), reason=reason, details={})


def _rule_all_true(spec, replicates) -> _Outcome:
    metric = spec["metric"]
    values = _values(replicates, metric)
    present = _present(values)
    k, n = sum(v != 0 for v in present), len(present)
    low, high = stats.proportion_interval(k, n)
    ok = n > 0 and k == n
    reason = f"holds in {k}/{n} replicate(s) (Wilson 95 % {_ci_text(low, high)})"
    return _Outcome(verdict="reproduced" if ok else "not reproduced", check="holds" if ok else "fails",
                    values=values, mean=(k / n if n else None), ci=[low, high], n=n, reason=reason, details={})


def _rule_dominant_axes(spec, replicates) -> _Outcome:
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
    reason = f"{gesture}: margin ({what}) mean {_fmt(m.mean)}, 95 % CI {_ci_text(m.low, m.high)} over n={m.n}"
    check = "holds" if m.mean is not None and m.mean > 0 else "fails"
    return _Outcome(verdict=verdict, check=check, values=margins, mean=m.mean, ci=[m.low, m.high], n=m.n,
                    reason=reason, details={"metrics": list(keys.values())})


def _rule_realtime_budget(spec, replicates) -> _Outcome:
    numbers = spec["paper_numbers"]
    missing = [k for k in ("seconds_per_frame", "frames", "clip_seconds") if k not in numbers]
    if missing:
        raise ConfigError(f"claim '{spec.get('id')}': rule 'realtime_budget' needs paper_numbers {missing}")
    spf, frames, clip = (float(numbers[k]) for k in ("seconds_per_frame", "frames", "clip_seconds"))
    processing = spf * frames
    ok = processing <= clip
    reason = (f"{_fmt(spf)} s/frame x {_fmt(frames)} frames = {processing:.4g} s of detection for a "
              f"{_fmt(clip)} s clip ({processing / clip:.3g}x the clip's duration): "
              f"{'fits' if ok else 'does not fit'} real time")
    return _Outcome(verdict="not applicable", check="consistent" if ok else "inconsistent", values=[],
                    mean=processing, ci=[None, None], n=0, reason=reason,
                    details={"processing_s": processing, "clip_s": clip})


_RULE_FUNCS = {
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
assert set(_RULE_FUNCS) == set(RULE_DOCS), "every rule is documented"

_NEEDS_NO_METRIC = {"realtime_budget"}

_REQUIRED_FIELDS = {
    "within": ("metric", "paper_value"),
    "greater": ("metric", "compare_to"),
    "proportion": ("paper_successes", "paper_trials", "successes_metric", "trials_metric"),
    "at_least": ("metric", "paper_value"),
    "at_most": ("metric", "paper_value"),
    "equals": ("metric", "paper_value"),
    "all_true": ("metric",),
    "dominant_axes": ("metric", "gesture", "axes"),
    "realtime_budget": ("paper_numbers",),
}


def _check_spec(spec: Mapping[str, Any]) -> None:
    """The fields a rule needs are present, before any metric is looked at (a claim whose
    metric is absent must still be a valid claim)."""
    cid, rule = spec.get("id", "?"), spec.get("rule")
    if rule not in _RULE_FUNCS:
        raise ConfigError(f"claim '{cid}': unknown rule '{rule}'; expected one of {list(RULES)}")
    missing = [f for f in _REQUIRED_FIELDS[rule] if spec.get(f) in (None, "", [], {})]
    if missing:
        raise ConfigError(f"claim '{cid}': rule '{rule}' needs {missing}")
    if rule == "dominant_axes":
        axes, among = list(spec["axes"]), list(spec.get("among") or _AXES)
        if not set(axes) <= set(among) or not set(among) <= set(_AXES):
            raise ConfigError(f"claim '{cid}': rule 'dominant_axes' needs axes within among within "
                              f"{list(_AXES)}, got axes={axes}, among={among}")


def _required_metrics(spec: Mapping[str, Any]) -> list[str]:
    rule = spec["rule"]
    if rule in _NEEDS_NO_METRIC:
        return []
    if rule == "proportion":
        return [spec.get("successes_metric") or "", spec.get("trials_metric") or ""]
    if rule == "dominant_axes":
        among = spec.get("among") or _AXES
        return [axis_share_key(spec["metric"], str(spec.get("gesture")), a) for a in among]
    keys = [spec["metric"]]
    if rule == "greater" and spec.get("compare_to"):
        keys.append(spec["compare_to"])
    return keys


# --------------------------------------------------------------------------- judging


def _merge_undefined(undefined) -> dict[str, str]:
    if undefined is None:
        return {}
    if isinstance(undefined, Mapping):
        return {str(k): str(v) for k, v in undefined.items()}
    out: dict[str, str] = {}
    for one in undefined:  # one mapping per replicate: the first reason per key
        for k, v in (one or {}).items():
            out.setdefault(str(k), str(v))
    return out


def judge_claims(
    specs: Iterable[Mapping[str, Any]],
    replicates: Sequence[Mapping[str, Any]],
    *,
    undefined: Mapping[str, str] | Sequence[Mapping[str, str]] | None = None,
    calibrated: Iterable[str] = (),
    data_source: str | None = None,
    min_replicates: int = DEFAULT_MIN_REPLICATES,
) -> list[dict[str, Any]]:
    """Verdict of every claim from a distribution over replicates.

    Parameters
    ----------
    specs : iterable of mappings
        Claim specifications (the fields of ``conf/paper/claims.yaml``).
    replicates : sequence of mappings
        One metrics dict per replicate (seed, or imported table); ``None`` or absent means
        not measured in that replicate.
    undefined : mapping or sequence of mappings, optional
        Why a metric is undefined (one mapping, or one per replicate: the first reason wins).
    calibrated : iterable of str
        Claim ids the data were tuned to (``data.calibrated_claims``).
    data_source : str, optional
        ``data.source`` of the replicates; decides claims with ``evidence_by_source``.
    min_replicates : int
        Fewest replicates deciding a measured claim when the spec sets none.

    Returns
    -------
    list of dict
        Per claim: ``id, statement, source, metric, rule, class, paper_value, paper_interval,
        tolerance, values`` (the judged quantity per replicate: the metric, the paired
        difference for ``greater``, the margin for ``dominant_axes``), ``mean, ci, n, verdict,
        check, reason, note, interpretations, interpretation, details``, and the keys of the
        single-run format: ``reproduced`` (mean of the metric), ``reproduced_interval``,
        ``status`` (``calibrated`` when the data were tuned to it, else ``out-of-sample``).
    """
    if not isinstance(replicates, Sequence) or isinstance(replicates, Mapping):
        raise ConfigError("replicates must be a list of metrics dicts (one per replicate)")
    undefined = _merge_undefined(undefined)
    calibrated = set(calibrated)
    out = []
    for spec in specs:
        spec = {k: _enum_value(v) for k, v in dict(spec).items()}
        out.append(_judge_one(spec, replicates, undefined, calibrated, data_source, min_replicates))
    return out


def _judge_one(spec, replicates, undefined, calibrated, data_source, min_replicates) -> dict[str, Any]:
    cid, rule = spec.get("id", "?"), spec.get("rule")
    _check_spec(spec)
    cls = evidence_class(spec, calibrated=calibrated, data_source=data_source)
    needed = int(spec.get("min_replicates") or min_replicates)
    metric = spec.get("metric") or ""
    measured_keys = _required_metrics(spec)
    absent = [k for k in measured_keys if not any(_num(r.get(k)) is not None for r in replicates)]
    if absent:
        key = absent[0]
        reason = undefined.get(key) or f"'{key}' was not measured in this run"
        outcome = _Outcome(verdict="not applicable", check="not measured", values=[], mean=None,
                           ci=[None, None], n=0, reason=reason, details={})
    else:
        outcome = _RULE_FUNCS[rule](spec, replicates)
        if cls != EVIDENCE:
            outcome["reason"] = f"{cls}, not evidence; check {outcome['check']}: {outcome['reason']}"
            outcome["verdict"] = "not applicable"
        elif outcome["n"] < needed:
            outcome["reason"] = (f"only {outcome['n']} replicate(s), {needed} needed to decide a measured claim; "
                                 f"{outcome['reason']}")
            outcome["verdict"] = "inconclusive"
    note = spec.get("note") or ""
    reason = outcome["reason"] + (f" ({note})" if note else "")
    raw = _mean_ci(_values(replicates, metric), metric) if metric and not absent else None
    interps = [str(i) for i in (spec.get("interpretations") or [])]
    return {
        "id": cid,
        "statement": spec.get("statement", ""),
        "source": spec.get("source", ""),
        "metric": metric,
        "rule": rule,
        "class": cls,
        "paper_value": spec.get("paper_value"),
        "paper_interval": spec.get("paper_interval"),
        "tolerance": spec.get("tolerance"),
        "values": [None if v is None else float(v) for v in outcome["values"]],
        "mean": outcome["mean"],
        "ci": outcome["ci"],
        "n": int(outcome["n"]),
        "min_replicates": needed,
        "verdict": outcome["verdict"],
        "check": outcome["check"],
        "reason": reason,
        "note": note,
        "interpretations": interps,
        "interpretation": bool(interps),
        "details": outcome["details"],
        # the single-run format (report/sweep read these)
        "reproduced": None if raw is None else raw.mean,
        "reproduced_interval": None if raw is None or raw.low is None else [raw.low, raw.high],
        "status": "calibrated" if cls == "calibrated" else "out-of-sample",
    }


def evaluate_claims(
    specs: Iterable[Mapping[str, Any]],
    metrics: Mapping[str, Any],
    *,
    undefined: Mapping[str, str] | None = None,
    calibrated: Iterable[str] = (),
    data_source: str | None = None,
    min_replicates: int = DEFAULT_MIN_REPLICATES,
) -> list[dict[str, Any]]:
    """Verdicts of one run: :func:`judge_claims` with a single replicate.

    One replicate never decides a measured claim, so measured claims come out
    ``inconclusive`` (unless ``min_replicates`` is 1); classes other than ``measured`` keep their
    check.
    """
    return judge_claims(specs, [metrics], undefined=undefined, calibrated=calibrated,
                        data_source=data_source, min_replicates=min_replicates)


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
        "| claim | class | paper | reproduced: mean [95 % CI] (n) | verdict | reason |",
        "| --- | --- | --- | --- | --- | --- |",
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
        cells = [statement, v["class"], paper, rep, f"**{v['verdict']}**", v["reason"]]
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
    the ablation that measures the sensitivity (with its figures when recorded)."""
    out = ["## Interpretations (where the paper is silent or unclear)", ""]
    for item in interpretations:
        sens = item.get("sensitivity") or "not yet measured in the committed results"
        measured = (f"Measured by `experiment={item['ablation']}`: {sens}." if item.get("ablation")
                    else "No experiment of this project can measure it.")
        out.append(
            f"- `{item['id']}` ({item['topic']}): the paper ({item['source']}): \"{item['paper_says']}\". "
            f"This project: {item['our_reading']}. Alternative: {item['alternative']}. {measured}"
        )
    return "\n".join(out) + "\n"
