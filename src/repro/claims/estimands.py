"""What a paper's number is compared with: one experiment of the paper's size, not a mean.

The paper reports one experiment. Each replicate of a reproduction is one experiment of the
paper's size (its training and test sets, its 50 real-time tests), so the replicates are draws
of the distribution the paper's experiment would be one more draw of, *if* the reproduction's
world were the paper's. The three rules here ask that question of a point value, a comparison
and a count; none of them gets stricter as replicates are added (the replicate mean's interval
does, which is why a mean-vs-tolerance rule ends up decided by its tolerance).

Each rule returns an :class:`~repro.claims.outcome.Outcome` with ``tests`` (name -> p-value) and
``decide`` (the verdict as a function of those p-values), so a multiplicity adjustment
(:mod:`repro.claims.multiplicity`) re-decides the same verdict from adjusted p-values with the
same code. The statistics come from :mod:`repro.evaluation.stats` (intervals),
:mod:`repro.evaluation.hypothesis_tests` (paired tests) and :mod:`repro.evaluation.predictive`
(predictive checks).
"""
from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from repro.evaluation import hypothesis_tests, predictive, stats
from repro.claims.outcome import Outcome, _ci_text, _mean_ci, _values, fmt

__all__ = ["ALPHA", "ESTIMAND_DOCS", "rule_predictive", "rule_comparison", "rule_count", "deciding_test"]

ALPHA = round(1.0 - stats.CONFIDENCE, 12)
"""Two-sided level of every test a verdict rests on (0.05)."""

ESTIMAND_DOCS: dict[str, str] = {
    "predictive": "The paper's value against the predictive distribution of one experiment of the paper's "
    "size (each replicate is one): two-sided rank p = 2 (1 + #{replicates at least as extreme on the nearer "
    "side}) / (1 + n), capped at 1 (the paper's experiment counted as one more draw: valid when it is "
    "exchangeable with the replicates). Inconsistent when p <= 0.05; inconclusive when the paper's value lies "
    "beyond every replicate but n is too small for p to reach 0.05 (n < 39); consistent otherwise. The check "
    "does not get stricter as replicates are added.",
    "greater": "Paired effect metric - compare_to per replicate (one paper-sized experiment each). Supported "
    "(contradicted) when the two-sided Wilcoxon signed-rank test, ties kept by Pratt's method, gives p <= 0.05 "
    "with the signed-rank sum above (below) 0; otherwise equivalent when TOST (two one-sided signed-rank tests "
    "against -delta and +delta, delta = the claim's tolerance, else the size of the paper's own margin) gives "
    "p <= 0.05; otherwise not robust (a paper-sized experiment may show either sign). Also the predictive "
    "probability that one experiment shows the paper's own margin or more: the share of replicates that do, "
    "with its Wilson 95 % interval.",
    "proportion": "A count of the paper (48 of 50) against the predictive distribution of the count in one "
    "experiment of the paper's size: a beta-binomial whose Beta(a, b) rate distribution is fitted by maximum "
    "likelihood to the per-replicate counts (overdispersion between experiments kept; when the replicates show "
    "none, the pooled binomial's Jeffreys posterior Beta(K + 1/2, N - K + 1/2)). Two-sided predictive p = "
    "2 min(P(X <= k), P(X >= k)), capped at 1; inconsistent when p <= 0.05, consistent otherwise (the reason "
    "says whether the paper's count is above or below the predictive range).",
}


def _p(tests: Mapping[str, float | None], name: str) -> float:
    p = tests.get(name)
    return 1.0 if p is None else float(p)


# --------------------------------------------------------------------------- point values


def rule_predictive(spec, replicates) -> Outcome:
    metric, paper = spec["metric"], float(spec["paper_value"])
    values = _values(replicates, metric)
    m = _mean_ci(values, metric)
    chk = predictive.predictive_check(values, paper)
    floor_blocks = chk.p_floor is not None and chk.p_floor > ALPHA

    def decide(tests: Mapping[str, float | None]) -> str:
        p = tests.get("predictive")
        if p is None:
            return "inconclusive"
        if p <= ALPHA:
            return "inconsistent"
        return "inconclusive" if chk.beyond_range and floor_blocks else "consistent"

    tests = {"predictive": chk.p_value}
    verdict = decide(tests)
    present = [v for v in values if v is not None]
    side = "above" if chk.n_at_or_below >= chk.n_at_or_above else "below"
    nearer = min(chk.n_at_or_below, chk.n_at_or_above)
    rng = "no replicate" if not present else f"replicates {fmt(min(present))} to {fmt(max(present))}"
    region = (f"values with p > {ALPHA:g} lie in {_ci_text(chk.low, chk.high)}" if chk.low is not None
              else f"{chk.n} replicates cannot give p <= {ALPHA:g} (smallest p {fmt(chk.p_floor)})")
    reason = (f"paper {fmt(paper)} vs one paper-sized experiment, n={chk.n} replicates ({rng}, mean {fmt(m.mean)}, "
              f"sd {fmt(m.sd)}): {chk.n_at_or_below} at or below, {chk.n_at_or_above} at or above; predictive "
              f"p = 2 (1 + {nearer}) / (1 + {chk.n}) = {fmt(chk.p_value)}; {region}"
              + (f"; the paper's value lies {side} every replicate" if chk.beyond_range else "") + f": {verdict}")
    return Outcome(verdict=verdict, check=verdict, values=values, mean=m.mean, ci=[m.low, m.high], n=m.n,
                   reason=reason, tests=tests, decide=decide,
                   details={"sd": m.sd, "predictive": chk.to_dict(),
                            "predictive_interval": [chk.low, chk.high]})


# --------------------------------------------------------------------------- comparisons


def rule_comparison(spec, replicates) -> Outcome:
    metric, other = spec["metric"], spec["compare_to"]
    a, b = _values(replicates, metric), _values(replicates, other)
    margin = float(spec.get("paper_margin") or 0.0)
    tol = float(spec.get("tolerance") or 0.0)
    delta = tol if tol > 0 else (abs(margin) if margin else None)
    c = hypothesis_tests.paired_comparison(a, b, margin=margin, delta=delta)
    d = hypothesis_tests.paired_difference(a, b)
    diffs = [None if x is None or y is None else x - y for x, y in zip(a, b)]

    def decide(tests: Mapping[str, float | None]) -> str:
        if tests.get("difference") is None and tests.get("equivalence") is None:
            return "inconclusive"
        if _p(tests, "difference") <= ALPHA and c.direction != 0:
            return "supported" if c.direction > 0 else "contradicted"
        if _p(tests, "equivalence") <= ALPHA:
            return "equivalent"
        return "not robust"

    tests = {"difference": c.p_value, "equivalence": c.p_equivalence}
    verdict = decide(tests)
    words = {"supported": f"the effect is positive (Wilcoxon p = {fmt(c.p_value)} <= {ALPHA:g})",
             "contradicted": f"the effect is negative (Wilcoxon p = {fmt(c.p_value)} <= {ALPHA:g})",
             "equivalent": f"equivalent within +/-{fmt(delta)} (TOST p = {fmt(c.p_equivalence)} <= {ALPHA:g})",
             "not robust": "neither sign nor equivalence established: one paper-sized experiment may show either",
             "inconclusive": "too few non-tied pairs for a test"}
    share = ("-" if c.share_at_margin is None else
             f"{int(round(c.share_at_margin * c.n))}/{c.n} = {fmt(c.share_at_margin)} (Wilson {_ci_text(*c.share_interval)})")
    reason = (f"{metric} - {other} per replicate: mean {fmt(c.mean)}, median {fmt(c.median)} over n={c.n} "
              f"(higher in {c.n_positive}, lower in {c.n_negative}, {c.n_ties} ties); Wilcoxon signed-rank "
              f"(ties by Pratt) p = {fmt(c.p_value)}; TOST within +/-{fmt(delta)} p = {fmt(c.p_equivalence)}; "
              f"the paper's margin {margin:+.4g} or more in {share}: {words[verdict]}")
    return Outcome(verdict=verdict, check=verdict, values=diffs, mean=d.mean, ci=[d.low, d.high], n=c.n,
                   reason=reason, tests=tests, decide=decide,
                   details={"paired_difference": d.to_dict(), "comparison": c.to_dict(), "compare_values": b,
                            "paper_margin": margin, "equivalence_margin": delta})


# --------------------------------------------------------------------------- counts


def rule_count(spec, replicates) -> Outcome:
    k_paper, n_paper = int(spec["paper_successes"]), int(spec["paper_trials"])
    k_key, n_key = spec["successes_metric"], spec["trials_metric"]
    ks, ns = _values(replicates, k_key), _values(replicates, n_key)
    pairs = [(int(k), int(n)) for k, n in zip(ks, ns) if k is not None and n is not None and n > 0]
    rates = [k / n if (k is not None and n) else None for k, n in zip(ks, ns)]
    m = stats.mean_interval(rates, bounds=(0.0, 1.0))
    if not pairs:
        return Outcome(verdict="inconclusive", check="not measured", values=rates, mean=None, ci=[None, None],
                       n=0, reason=f"no '{k_key}' / '{n_key}' in any replicate", details={})
    chk = predictive.count_predictive_check([p[0] for p in pairs], [p[1] for p in pairs], k_paper, n_paper)
    fit = chk.fit

    def decide(tests: Mapping[str, float | None]) -> str:
        return "inconsistent" if _p(tests, "predictive") <= ALPHA else "consistent"

    tests = {"predictive": chk.p_value}
    verdict = decide(tests)
    k, n = sum(p[0] for p in pairs), sum(p[1] for p in pairs)
    lo, hi = chk.interval
    where = "inside" if lo <= k_paper <= hi else ("above" if k_paper > hi else "below")
    rate_sd = float(np.std([p[0] / p[1] for p in pairs], ddof=1)) if len(pairs) > 1 else None
    binom_sd = float(np.sqrt(k / n * (1 - k / n) * np.mean([1 / p[1] for p in pairs])))
    homog = ("" if fit.homogeneity_chi2 is None else
             f"; homogeneity chi2 {fit.homogeneity_chi2:.4g} on {fit.homogeneity_df} df, p = {fit.homogeneity_p:.3g}")
    reason = (f"{len(pairs)} replicate(s), pooled {k}/{n} = {k / n:.4f}; per-replicate rate sd {fmt(rate_sd)} vs "
              f"{binom_sd:.4g} binomial{homog}; beta-binomial ({fit.method}, a = {fit.a:.4g}, b = {fit.b:.4g}, "
              f"rho = {fit.rho:.3g}): the counts of one {n_paper}-test experiment with predictive p > {ALPHA:g} are "
              f"[{lo}, {hi}] (pooled binomial: [{chk.binomial_interval[0]}, {chk.binomial_interval[1]}]); "
              f"the paper's {k_paper} lies {where}, predictive p = {fmt(chk.p_value)}: {verdict}")
    protocol = _protocol(spec, replicates, n_paper)
    if protocol:
        reason = f"{reason} ({protocol['text']})"
    ci = stats.proportion_interval(k, n)
    return Outcome(verdict=verdict, check=verdict, values=rates, mean=m.mean, ci=[m.low, m.high], n=len(pairs),
                   reason=reason, tests=tests, decide=decide,
                   details={"pooled_successes": k, "pooled_trials": n, "pooled_ci": list(ci), "protocol": protocol,
                            "predictive_interval": [lo, hi], "binomial_predictive_interval": list(chk.binomial_interval),
                            "count_check": chk.to_dict(),
                            "fisher_p": stats.fisher_two_proportions(k_paper, n_paper, k, n),
                            "reproduction_better": bool(verdict == "inconsistent" and k_paper < lo)})


def _protocol(spec, replicates, n_paper: int) -> dict[str, Any] | None:
    """Persons x tests per person of each replicate (``units_metric``) against the paper's one
    test per person: tests of one person share that person's hand, so a replicate of 50 persons
    x 4 tests is not four times the evidence of the paper's 50 x 1."""
    key = spec.get("units_metric")
    if not key:
        return None
    pairs = [(int(u), int(n)) for u, n in zip(_values(replicates, key), _values(replicates, spec["trials_metric"]))
             if u is not None and n is not None and u > 0]
    if not pairs:
        return None
    persons = sorted({u for u, _ in pairs})
    per_person = sorted({n / u for u, n in pairs})
    paper = all(n == u == n_paper for u, n in pairs)
    shape = "; ".join(f"{u} persons x {n / u:.3g} tests" for u, n in sorted(set(pairs)))
    text = (f"each replicate {shape}: the paper's protocol, {n_paper} people tested once" if paper else
            f"each replicate {shape}, the paper {n_paper} people tested once: not the paper's protocol"
            + ("; tests of one person are clustered, so the fitted spread is of tests, not of persons"
               if max(per_person) > 1 else ""))
    return {"persons": persons, "tests_per_person": per_person, "paper_protocol": paper, "text": text}


def deciding_test(rule: str, verdict: str) -> str | None:
    """The test whose p-value a verdict reads (``p_value`` / ``p_holm`` of a claim)."""
    if rule in ("predictive", "proportion"):
        return "predictive"
    if rule == "greater":
        return "equivalence" if verdict == "equivalent" else "difference"
    return None


RULES: dict[str, Callable[[Any, Any], Outcome]] = {
    "predictive": rule_predictive,
    "greater": rule_comparison,
    "proportion": rule_count,
}
