"""The paper's claims judged against a reproduction: a distribution over replicates.

Claims are declared in ``conf/paper/claims.yaml`` (id, statement, source, the metric that
answers it, a rule, and an *evidence class*); the readings this project makes where the paper
is silent are in ``conf/paper/interpretations.yaml`` and claims that rest on one name it.

A reproduction is a set of replicates (seeds, or several imported recordings): each is one
run's metrics dict, and :func:`judge_claims` gives every claim a verdict from their
distribution. Every interval comes from :mod:`repro.evaluation.stats`, every test from
:mod:`repro.evaluation.hypothesis_tests` and :mod:`repro.evaluation.predictive`.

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
Each rule's text in :data:`RULE_DOCS` is what the report shows; the functions implement it
(:mod:`repro.claims.rules`; the paper's point values, comparisons and counts against one
experiment of the paper's size in :mod:`repro.claims.estimands`; Holm's adjustment over the
measured claims in :mod:`repro.claims.multiplicity`; words in :mod:`repro.claims.vocabulary`,
summaries and Markdown in :mod:`repro.claims.text`). A comparison's ``margin_from`` names the two
claims whose paper values' difference is the paper's own margin. Below ``min_replicates`` replicates (spec value, else the caller's default
:data:`DEFAULT_MIN_REPLICATES`) a measured claim is ``inconclusive``: one seed never decides.
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

from repro.claims.estimands import ALPHA
from repro.claims.rules import (
    CI_KINDS,
    RULE_DOCS,
    RULE_FUNCS as _RULE_FUNCS,
    RULES,
    Outcome as _Outcome,
    _AXES,
    _mean_ci,
    _num,
    _values,
    axis_share_key,
)
from repro.claims.text import (
    check_interpretation_refs,
    claims_markdown,
    interpretations_markdown,
    summary_counts,
    summary_line,
)
from repro.claims.multiplicity import adjust_family
from repro.claims.vocabulary import CLASS_DOCS, DEFAULT_MIN_REPLICATES, EVIDENCE, EVIDENCE_CLASSES, VERDICTS
from repro.errors import ConfigError


__all__ = [
    "VERDICTS",
    "EVIDENCE_CLASSES",
    "EVIDENCE",
    "RULES",
    "RULE_DOCS",
    "CI_KINDS",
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


_NEEDS_NO_METRIC = {"realtime_budget", "paper_rate_range"}

_REQUIRED_FIELDS = {
    "within": ("metric", "paper_value"),
    "predictive": ("metric", "paper_value"),
    "greater": ("metric", "compare_to"),
    "proportion": ("paper_successes", "paper_trials", "successes_metric", "trials_metric"),
    "at_least": ("metric", "paper_value"),
    "at_most": ("metric", "paper_value"),
    "equals": ("metric", "paper_value"),
    "all_true": ("metric",),
    "dominant_axes": ("metric", "gesture", "axes"),
    "rate_at_least": ("paper_value", "successes_metric", "trials_metric"),
    "realtime_budget": ("paper_numbers",),
    "paper_rate_range": ("paper_numbers",),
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
    if rule in ("proportion", "rate_at_least"):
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
        ``status`` (``calibrated`` when the data were tuned to it, else ``out-of-sample``); and
        the tests: ``alpha``, ``tests`` ({name: {p, p_holm}}), ``p_value`` (the test the verdict
        reads), ``p_holm`` and ``verdict_holm`` (Holm over the measured claims' tests; outside the
        family ``verdict_holm`` is ``verdict`` and ``p_holm`` ``None``), ``paper_margin`` of a
        comparison with ``margin_from``.
    """
    if not isinstance(replicates, Sequence) or isinstance(replicates, Mapping):
        raise ConfigError("replicates must be a list of metrics dicts (one per replicate)")
    undefined = _merge_undefined(undefined)
    calibrated = set(calibrated)
    specs = [{k: _enum_value(v) for k, v in dict(spec).items()} for spec in specs]
    paper_values = {s.get("id"): s.get("paper_value") for s in specs}
    out, outcomes, members = [], [], []
    for spec in specs:
        spec = _with_margin(spec, paper_values)
        record, outcome, member = _judge_one(spec, replicates, undefined, calibrated, data_source, min_replicates)
        out.append(record)
        outcomes.append(outcome)
        members.append(member)
    adjust_family(out, outcomes, members)
    for record in out:
        if record["p_holm"] is not None:
            record["reason"] += (f"; Holm over the {record['holm_family']} tests of the measured claims: "
                                 f"p = {record['p_holm']:.3g}, {record['verdict_holm']}")
    return out


def _with_margin(spec: dict[str, Any], paper_values: Mapping[str, Any]) -> dict[str, Any]:
    """``paper_margin`` of a comparison from ``margin_from: [a, b]``: paper value of claim a
    minus that of claim b (the paper's own effect, from the numbers it states once)."""
    ids = spec.get("margin_from") or []
    if not ids:
        return spec
    cid = spec.get("id", "?")
    if len(ids) != 2 or any(paper_values.get(i) is None for i in ids):
        raise ConfigError(f"claim '{cid}': margin_from needs two claim ids with a paper_value, got {list(ids)}")
    return {**spec, "paper_margin": float(paper_values[ids[0]]) - float(paper_values[ids[1]])}


def _judge_one(spec, replicates, undefined, calibrated, data_source, min_replicates) -> dict[str, Any]:
    cid, rule = spec.get("id", "?"), spec.get("rule")
    _check_spec(spec)
    cls = evidence_class(spec, calibrated=calibrated, data_source=data_source)
    needed = int(spec.get("min_replicates") or min_replicates)
    metric = spec.get("metric") or ""
    measured_keys = _required_metrics(spec)
    absent = [k for k in measured_keys if not any(_num(r.get(k)) is not None for r in replicates)]
    member = False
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
        else:
            member = bool(outcome.get("tests"))
    note = spec.get("note") or ""
    reason = outcome["reason"] + (f" ({note})" if note else "")
    raw = _mean_ci(_values(replicates, metric), metric) if metric and not absent else None
    interps = [str(i) for i in (spec.get("interpretations") or [])]
    record = {
        "id": cid,
        "statement": spec.get("statement", ""),
        "heading": spec.get("heading") or spec.get("statement", ""),
        "source": spec.get("source", ""),
        "metric": metric,
        "rule": rule,
        "class": cls,
        "paper_value": spec.get("paper_value"),
        "paper_interval": spec.get("paper_interval"),
        "paper_interval_kind": spec.get("paper_interval_kind") or "",
        "tolerance": spec.get("tolerance"),
        "values": [None if v is None else float(v) for v in outcome["values"]],
        "mean": outcome["mean"],
        "ci": outcome["ci"],
        "ci_kind": CI_KINDS[rule].kind if rule in CI_KINDS else None,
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
        "alpha": ALPHA,
    }
    if spec.get("paper_margin") is not None:
        record["paper_margin"] = spec["paper_margin"]
    return record, outcome, member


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


