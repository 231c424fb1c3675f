"""Claim verdicts over replicates: each rule on constructed inputs whose answer is known."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from repro.evaluation import hypothesis_tests, predictive, stats
from repro.claims import (
    CLASS_DOCS,
    EVIDENCE_CLASSES,
    RULE_DOCS,
    VERDICTS,
    check_interpretation_refs,
    claims_markdown,
    evaluate_claims,
    evidence_class,
    judge_claims,
    summary_counts,
    summary_line,
)
from repro.errors import ConfigError
from repro.evaluation.variance_axes import axis_share_metrics, axis_shares

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = yaml.safe_load((ROOT / "conf" / "paper" / "claims.yaml").read_text())
INTERPRETATIONS = yaml.safe_load((ROOT / "conf" / "paper" / "interpretations.yaml").read_text())["interpretations"]

WITHIN = {"id": "w", "metric": "s", "rule": "within", "paper_value": 0.6, "tolerance": 0.05}
GREATER = {"id": "g", "metric": "a", "rule": "greater", "compare_to": "b"}
ACCURACY = {"id": "acc", "metric": "accuracy_people", "rule": "proportion", "paper_successes": 48,
            "paper_trials": 50, "successes_metric": "k", "trials_metric": "n"}


def _reps(**columns):
    """Replicates from columns of equal length: _reps(s=[...], t=[...])."""
    n = len(next(iter(columns.values())))
    return [{k: v[i] for k, v in columns.items()} for i in range(n)]


def _one(spec, replicates, **kw):
    (v,) = judge_claims([spec], replicates, **kw)
    return v


# --------------------------------------------------------------------------- within


def test_within_ci_inside_the_band_is_reproduced():
    v = _one(WITHIN, _reps(s=[0.59, 0.60, 0.61, 0.60, 0.60, 0.59, 0.61]))
    assert v["verdict"] == "reproduced" and v["n"] == 7
    assert v["ci"][0] >= 0.55 and v["ci"][1] <= 0.65
    assert v["mean"] == pytest.approx(0.6) and len(v["values"]) == 7


def test_within_mean_exactly_at_the_edge_with_spread_is_inconclusive():
    edge = 0.6 + 0.05
    values = [edge - 0.01, edge + 0.01] * 5  # mean exactly at the edge, CI straddles it
    v = _one(WITHIN, _reps(s=values))
    assert v["mean"] == pytest.approx(edge)
    assert v["ci"][0] < edge < v["ci"][1]
    assert v["verdict"] == "inconclusive" and "straddles" in v["reason"]


def test_within_mean_exactly_at_the_edge_without_spread_is_reproduced():
    edge = 0.6 + 0.05
    v = _one(WITHIN, _reps(s=[edge] * 5))
    assert v["ci"] == [edge, edge] and v["verdict"] == "reproduced"  # edges belong to the band


def test_within_ci_straddling_the_edge_is_inconclusive_and_outside_is_not_reproduced():
    straddle = _one(WITHIN, _reps(s=[0.60, 0.66, 0.72, 0.62, 0.70]))
    assert straddle["ci"][0] < 0.65 < straddle["ci"][1] and straddle["verdict"] == "inconclusive"
    outside = _one(WITHIN, _reps(s=[0.50, 0.51, 0.49, 0.50, 0.50]))
    assert outside["ci"][1] < 0.55 and outside["verdict"] == "not reproduced"


def test_the_seed_mean_decides_not_one_seed():
    # issue 10: seeds range widely but the mean sits on the paper's value
    rng = np.random.default_rng(0)
    values = list(0.6337 + rng.normal(0, 0.01, 20))
    v = _one({**WITHIN, "paper_value": 0.6337}, _reps(s=values))
    assert v["verdict"] == "reproduced"
    single = evaluate_claims([{**WITHIN, "paper_value": 0.6337}], {"s": values[0]})[0]
    assert single["verdict"] == "inconclusive" and "1 replicate(s), 5 needed" in single["reason"]


# --------------------------------------------------------------------------- point values: one experiment


PREDICTIVE = {"id": "p", "metric": "s", "rule": "predictive", "paper_value": 0.6337}


def test_paper_value_in_the_tail_of_a_wide_distribution_is_consistent_where_the_mean_rule_rejects():
    """Issue 22: a paper value in the upper tail of a wide predictive distribution is one plausible
    experiment; the old mean-vs-tolerance rule calls it not reproduced."""
    rng = np.random.default_rng(3)
    values = list(rng.normal(0.50, 0.10, 20))
    v = _one(PREDICTIVE, _reps(s=values))
    above = sum(x >= 0.6337 for x in values)
    assert 0 < above < 5  # in the tail, not beyond it
    assert v["verdict"] == "consistent" and v["check"] == "consistent"
    assert v["p_value"] == pytest.approx(2 * (1 + above) / 21)
    assert f"p = 2 (1 + {above}) / (1 + 20)" in v["reason"] and v["reason"].endswith("consistent")
    old = _one({**PREDICTIVE, "rule": "within", "tolerance": 0.05}, _reps(s=values))
    assert old["verdict"] == "not reproduced"


def test_the_predictive_check_does_not_get_stricter_with_more_replicates():
    """The same world, 20 to 2000 replicates: the paper's value at the 15th percentile stays
    consistent (the mean rule turns 'not reproduced' as its interval narrows); and when the paper's
    value is a draw of the world, 'inconsistent' stays at most at 5 % of experiments."""
    dist = stats_normal = __import__("scipy").stats.norm(0.6, 0.08)
    paper = float(stats_normal.ppf(0.15))
    rng = np.random.default_rng(0)
    for n in (20, 200, 2000):
        values = list(dist.rvs(n, random_state=rng))
        assert _one({**PREDICTIVE, "paper_value": paper}, _reps(s=values))["verdict"] == "consistent", n
    mean_rule = _one({**PREDICTIVE, "rule": "within", "tolerance": 0.05, "paper_value": paper},
                     _reps(s=list(dist.rvs(2000, random_state=rng))))
    assert mean_rule["verdict"] == "not reproduced"
    for n in (40, 400):
        rejected = [predictive.predictive_check(dist.rvs(n, random_state=rng), float(dist.rvs(random_state=rng))).p_value
                    <= 0.05 for _ in range(400)]
        assert np.mean(rejected) <= 0.075, n  # nominal 0.05; binomial noise of 400 draws ~0.011


def test_a_value_far_outside_is_inconsistent_only_when_enough_replicates_can_say_so():
    rng = np.random.default_rng(1)
    few = _one(PREDICTIVE, _reps(s=list(rng.normal(0.3, 0.02, 20))))
    assert few["verdict"] == "inconclusive" and few["p_value"] == pytest.approx(2 / 21)
    assert "cannot give p <= 0.05" in few["reason"] and "above every replicate" in few["reason"]
    many = _one(PREDICTIVE, _reps(s=list(rng.normal(0.3, 0.02, 60))))
    assert many["verdict"] == "inconsistent" and many["p_value"] == pytest.approx(2 / 61)
    chk = many["details"]["predictive"]
    assert chk["high"] < 0.6337 and chk["low"] is not None


def test_predictive_interval_and_verdict_read_the_same_statistic():
    x = np.linspace(0.0, 1.0, 79)  # 79 replicates: p = 2 (1 + j) / 80 > 0.05 from j = 1 on
    chk = predictive.predictive_check(x, 0.5)
    assert (chk.low, chk.high) == (x[1], x[-2])
    for value in (x[1], x[-2], 0.5):
        assert predictive.predictive_check(x, value).p_value > 0.05
    for value in (x[0] + 1e-9, x[-1] - 1e-9):  # beyond the interval: one replicate on the near side
        assert predictive.predictive_check(x, value).p_value == pytest.approx(2 * 2 / 80)
    assert predictive.predictive_check(x, -1).p_value == pytest.approx(2 / 80)  # = 0.025 <= 0.05


# --------------------------------------------------------------------------- comparisons


def test_greater_difference_centred_on_zero_is_not_robust():
    a = [0.60, 0.62, 0.58, 0.61, 0.59, 0.60]
    d = [0.01, -0.01, 0.02, -0.02, 0.005, -0.005]
    v = _one(GREATER, _reps(a=a, b=[x - y for x, y in zip(a, d)]))
    assert v["mean"] == pytest.approx(0.0, abs=1e-12)
    assert v["verdict"] == "not robust"  # no margin given: no equivalence test
    cmp = v["details"]["comparison"]
    assert cmp["p_value"] is not None and cmp["p_value"] > 0.5 and "Wilcoxon signed-rank" in v["reason"]
    assert cmp["p_equivalence"] is None and v["values"] == pytest.approx(d)


def test_greater_above_and_below_zero():
    a = [0.60, 0.61, 0.62, 0.63, 0.64, 0.65]
    up = _one(GREATER, _reps(a=a, b=[x - 0.05 + 0.001 * i for i, x in enumerate(a)]))
    assert up["verdict"] == "supported" and up["p_value"] <= 0.05
    down = _one(GREATER, _reps(a=a, b=[x + 0.05 + 0.001 * i for i, x in enumerate(a)]))
    assert down["verdict"] == "contradicted" and down["p_value"] == up["p_value"]


def test_greater_uses_the_statistics_module():
    a, b = [0.6, 0.7, 0.65, 0.62, 0.66], [0.61, 0.64, 0.66, 0.6, 0.6]
    v = _one(GREATER, _reps(a=a, b=b))
    assert v["details"]["paired_difference"] == hypothesis_tests.paired_difference(a, b).to_dict()
    assert v["details"]["comparison"] == hypothesis_tests.paired_comparison(a, b).to_dict()


def test_tied_pairs_stay_in_the_signed_rank_test():
    """11 of 20 pairs tied (issue 22): Pratt's method ranks them, the 'wilcox' method drops them."""
    d = np.array([0.0] * 11 + [-0.05, -0.08, -0.02, -0.11, 0.01, -0.07, -0.04, -0.09, -0.03])
    b = np.full(20, 0.6)
    v = _one(GREATER, _reps(a=list(b + d), b=list(b)))
    cmp = v["details"]["comparison"]
    assert cmp["n_ties"] == 11 and "11 ties" in v["reason"]
    pratt = __import__("scipy").stats.wilcoxon(d, zero_method="pratt").pvalue
    wilcox = __import__("scipy").stats.wilcoxon(d, zero_method="wilcox").pvalue
    assert cmp["p_value"] == pytest.approx(pratt, rel=1e-9)
    assert abs(pratt - wilcox) > 1e-3  # the two methods differ here, so the test can tell
    assert v["details"]["paired_difference"]["p_value"] == pytest.approx(pratt, rel=1e-9)


def test_equivalent_only_where_the_effects_are_narrow_and_never_with_the_wide_label():
    rng = np.random.default_rng(4)
    b = rng.normal(0.6, 0.05, 20)
    spec = {**GREATER, "tolerance": 0.02}
    narrow = _one(spec, _reps(a=list(b + rng.normal(0, 0.004, 20)), b=list(b)))
    wide = _one(spec, _reps(a=list(b + rng.normal(0, 0.15, 20)), b=list(b)))
    assert narrow["verdict"] == "equivalent" and narrow["p_value"] <= 0.05
    assert "equivalent within +/-0.02 (TOST" in narrow["reason"]
    assert wide["verdict"] == "not robust" and wide["details"]["comparison"]["p_equivalence"] > 0.05
    # both wide and narrow are centred near 0: only the spread separates the labels
    assert narrow["details"]["comparison"]["p_value"] > 0.05 and wide["details"]["comparison"]["p_value"] > 0.05


def test_the_papers_margin_comes_from_its_own_values_and_gives_a_predictive_share():
    specs = [{"id": "pa", "metric": "x", "rule": "predictive", "paper_value": 0.6337},
             {"id": "pb", "metric": "y", "rule": "predictive", "paper_value": 0.6101},
             {**GREATER, "metric": "x", "compare_to": "y", "margin_from": ["pa", "pb"]}]
    d = [0.03, 0.05, -0.01, 0.0, 0.024, 0.02, -0.2, 0.1]
    verdicts = judge_claims(specs, _reps(x=[0.6 + e for e in d], y=[0.6] * 8))
    g = verdicts[2]
    assert g["paper_margin"] == pytest.approx(0.0236)
    cmp = g["details"]["comparison"]
    assert cmp["share_at_margin"] == pytest.approx(4 / 8) and cmp["delta"] == pytest.approx(0.0236)
    assert cmp["share_interval"] == pytest.approx(list(stats.proportion_interval(4, 8)))
    assert "+0.0236 or more in 4/8" in g["reason"]
    with pytest.raises(ConfigError, match="margin_from needs two claim ids"):
        judge_claims([{**GREATER, "margin_from": ["pa", "nope"]}], [{}])


# --------------------------------------------------------------------------- counts


def test_48_of_50_against_200_of_200_many_seeds_is_inconsistent_the_reproduction_better():
    v = _one(ACCURACY, _reps(k=[200] * 5, n=[200] * 5))
    d = v["details"]
    assert (d["pooled_successes"], d["pooled_trials"]) == (1000, 1000)
    assert d["count_check"]["fit"]["method"].startswith("pooled binomial")
    lo, hi = d["predictive_interval"]
    assert hi == 50 and lo > 48 and v["verdict"] == "inconsistent" and "lies below" in v["reason"]
    assert d["reproduction_better"] is True and v["p_value"] <= 0.05


def test_a_reproduction_near_the_papers_rate_is_consistent_and_a_worse_one_is_not():
    v = _one(ACCURACY, _reps(k=[190, 193, 191, 192, 194], n=[200] * 5))
    lo, hi = v["details"]["predictive_interval"]
    assert lo <= 48 <= hi and v["verdict"] == "consistent" and "lies inside" in v["reason"]
    worse = _one(ACCURACY, _reps(k=[150, 148, 152, 151, 149], n=[200] * 5))
    assert worse["verdict"] == "inconsistent" and "lies above" in worse["reason"]


def test_an_overdispersed_count_gets_the_wider_beta_binomial_interval():
    """Replicates whose rates vary far more than binomial noise (sd 0.05 vs 0.014): 40 of 50 is a
    plausible experiment of that world, not of a pooled binomial."""
    k = [200, 170, 196, 182, 199, 160, 190, 178, 197, 186, 175, 194, 165, 199, 188, 180, 192, 172, 198, 184]
    v = _one({**ACCURACY, "paper_successes": 40}, _reps(k=k, n=[200] * 20))
    d = v["details"]
    fit = d["count_check"]["fit"]
    assert fit["method"] == "maximum likelihood" and fit["homogeneity_p"] < 1e-6
    lo, hi = d["predictive_interval"]
    blo, bhi = d["binomial_predictive_interval"]
    assert hi - lo > bhi - blo and lo <= 40 < blo
    assert v["verdict"] == "consistent"
    # the ML fit is scipy's beta-binomial likelihood at its maximum
    from scipy import stats as st

    nll = lambda a, b: -st.betabinom.logpmf(k, 200, a, b).sum()  # noqa: E731
    best = nll(fit["a"], fit["b"])
    for fa, fb in ((1.05, 1.0), (0.95, 1.0), (1.0, 1.05), (1.0, 0.95)):
        assert nll(fit["a"] * fa, fit["b"] * fb) > best - 1e-6


def test_the_beta_binomial_fit_recovers_a_known_overdispersion():
    from scipy import stats as st

    k = st.betabinom.rvs(200, 30.0, 1.5, size=400, random_state=np.random.default_rng(5))
    fit = predictive.fit_betabinom(list(k), [200] * 400)
    assert fit.mean == pytest.approx(30 / 31.5, abs=0.005)
    assert fit.rho == pytest.approx(1 / 32.5, rel=0.25)
    assert predictive.fit_betabinom([192] * 20, [200] * 20).method.startswith("pooled binomial")  # no spread at all
    homogeneous = list(st.binom.rvs(200, 0.96, size=20, random_state=np.random.default_rng(6)))
    near = predictive.count_predictive_check(homogeneous, [200] * 20, 48, 50)
    width = lambda iv: iv[1] - iv[0]  # noqa: E731
    assert width(near.binomial_interval) <= width(near.interval) <= width(near.binomial_interval) + 1


# --------------------------------------------------------------------------- multiplicity


def test_holm_over_the_measured_claims_removes_a_marginal_verdict():
    rng = np.random.default_rng(7)
    b = list(rng.normal(0.6, 0.05, 12))
    strong = [x + 0.05 + rng.normal(0, 0.01) for x in b]
    d_marg = [0.012, -0.004, 0.020, -0.011, -0.006, 0.015, 0.010, 0.018, -0.002, 0.009, 0.014, 0.011]
    marginal = [x + e for x, e in zip(b, d_marg)]
    specs = [{**GREATER, "id": "strong", "metric": "s1", "compare_to": "b"},
             {**GREATER, "id": "marginal", "metric": "s2", "compare_to": "b"},
             {**PREDICTIVE, "id": "point", "metric": "s2"},
             {**GREATER, "id": "apart", "metric": "s2", "compare_to": "b", "evidence": "not_comparable"}]
    by_id = {v["id"]: v for v in judge_claims(specs, _reps(s1=strong, s2=marginal, b=b))}
    s, m, pt, apart = by_id["strong"], by_id["marginal"], by_id["point"], by_id["apart"]
    assert s["verdict"] == s["verdict_holm"] == "supported"
    assert m["verdict"] == "supported" and 0.025 < m["p_value"] <= 0.05
    assert m["verdict_holm"] == "not robust" and m["p_holm"] > 0.05
    assert "Holm over the 3 tests" in m["reason"] and m["holm_family"] == 3  # 2 differences + 1 predictive
    raw = sorted([s["p_value"], m["p_value"], pt["p_value"]])
    assert m["p_holm"] == pytest.approx(max(3 * raw[0], 2 * raw[1]))  # Holm's step-down by hand
    assert apart["p_holm"] is None and apart["verdict_holm"] == apart["verdict"] == "not applicable"
    assert apart["holm_family"] is None and apart["tests"]["difference"]["p_holm"] is None
    assert hypothesis_tests.holm([0.01, None, 0.04, 0.03]) == pytest.approx([0.03, None, 0.06, 0.06])


# --------------------------------------------------------------------------- replicates


def test_one_replicate_never_decides_a_measured_claim():
    for spec, rep in ((WITHIN, {"s": 0.6}), (GREATER, {"a": 0.9, "b": 0.1}),
                      (ACCURACY, {"k": 48, "n": 50})):
        v = evaluate_claims([spec], rep)[0]
        assert v["class"] == "measured" and v["verdict"] == "inconclusive", spec["id"]
        assert "5 needed" in v["reason"]
    spec = {**WITHIN, "min_replicates": 2}
    assert _one(spec, _reps(s=[0.6, 0.6]))["verdict"] == "reproduced"
    assert _one(WITHIN, _reps(s=[0.6, 0.6]), min_replicates=3)["verdict"] == "inconclusive"


def test_missing_metric_is_not_applicable_with_the_reason():
    v = _one({**WITHIN, "note": "needs video"}, [{"s": None}, {}],
             undefined=[{"s": "train: all points fall into one cluster"}, {}])
    assert v["verdict"] == "not applicable" and "one cluster" in v["reason"] and "needs video" in v["reason"]
    assert v["check"] == "not measured"


def test_replicates_must_be_a_list():
    with pytest.raises(ConfigError, match="list of metrics"):
        judge_claims([WITHIN], {"s": 0.6})


def test_unknown_rule_and_class_are_clear_errors():
    with pytest.raises(ConfigError, match="claim 'w': unknown rule 'nearly'"):
        judge_claims([{**WITHIN, "rule": "nearly"}], [{"s": 0.6}])
    with pytest.raises(ConfigError, match="claim 'w': evidence 'anecdotal'"):
        judge_claims([{**WITHIN, "evidence": "anecdotal"}], [{"s": 0.6}])


# --------------------------------------------------------------------------- classes


def test_calibrated_and_by_construction_are_never_counted_as_reproduced():
    specs = [{**WITHIN, "id": "cal"}, {"id": "size", "metric": "n_train", "rule": "equals", "paper_value": 80,
                                        "evidence": "by_construction"}, {**WITHIN, "id": "meas"}]
    reps = _reps(s=[0.6] * 6, n_train=[80] * 6)
    verdicts = judge_claims(specs, reps, calibrated=["cal"])
    by_id = {v["id"]: v for v in verdicts}
    assert by_id["cal"]["class"] == "calibrated" and by_id["cal"]["status"] == "calibrated"
    assert by_id["size"]["class"] == "by construction" and by_id["meas"]["status"] == "out-of-sample"
    for cid in ("cal", "size"):
        assert by_id[cid]["verdict"] == "not applicable" and by_id[cid]["check"] == "holds"
    counts = summary_counts(verdicts)
    assert counts["measured"]["reproduced"] == 1
    assert counts["other"]["calibrated"] == ["cal"] and counts["other"]["by construction"] == ["size"]
    line = summary_line(verdicts)
    assert line.startswith("measured claims: 1 reproduced, 0 not reproduced, 0 inconclusive")
    assert "1 calibrated (cal)" in line and "1 by construction (size)" in line


def test_no_committed_claim_of_a_non_evidence_class_counts_as_reproduced():
    """Every committed claim, fed replicates that satisfy every rule, on each data source."""
    specs = CLAIMS["claims"]
    good = {"silhouette_train": 0.62, "baseline_silhouette_train": 0.60, "silhouette_test": 0.63,
            "baseline_silhouette_test": 0.61, "accuracy_people_correct": 192, "n_people_videos": 200,
            "detection_time_s_per_frame": 0.01, "em_converged": 1, "task_success_rate": 1.0,
            "n_train_videos": 80, "n_train_points": 1680, "n_test_videos": 8, "n_frames": 150,
            "n_people_persons": 50}
    shares = {"wave": (0.45, 0.45, 0.1), "pick": (0.2, 0.7, 0.1), "stack": (0.33, 0.33, 0.34),
              "push": (0.1, 0.3, 0.6)}  # Fig. 4 and, over x-y only, Fig. 6
    for split in ("train", "test"):
        for g, xyz in shares.items():
            for a, share in zip("xyz", xyz):
                good[f"axis_share_{split}_{g}_{a}"] = share
    reps = []
    for i in range(8):  # a small spread so intervals exist
        reps.append({k: (v + 0.001 * (i % 3) if isinstance(v, float) and k != "task_success_rate" else v)
                     for k, v in good.items()})
    calibrated = ["table3_silhouette_proposed"]
    for source in ("synthetic", "landmarks", None):
        verdicts = judge_claims(specs, reps, calibrated=calibrated, data_source=source)
        for v in verdicts:
            if v["class"] != "measured":
                assert v["verdict"] == "not applicable", (source, v["id"])
        counted = {v["id"] for v in verdicts if v["class"] == "measured"
                   and v["verdict"] in ("reproduced", "consistent", "supported")}
        assert not counted & set(calibrated)
        assert not counted & {"train_videos", "train_points", "test_videos", "frames_per_video", "realtime_persons",
                              "em_converges", "robot_executes_tasks"}
        axis = {v["id"] for v in verdicts if v["id"].startswith(("fig4", "fig6"))}
        if source == "landmarks":
            assert axis <= counted  # evidence on imported data
        else:
            assert not axis & counted  # by construction on synthetic (and unknown) data


def test_evidence_class_depends_on_the_data_source():
    spec = {"id": "ax", "evidence": "measured", "evidence_by_source": {"synthetic": "by_construction",
                                                                       "landmarks": "measured"}}
    assert evidence_class(spec, data_source="synthetic") == "by construction"
    assert evidence_class(spec, data_source="landmarks") == "measured"
    assert evidence_class(spec, data_source="video") == "measured"  # the declared class
    assert evidence_class(spec) == "by construction"  # unknown source: never evidence
    assert evidence_class(spec, calibrated=["ax"], data_source="landmarks") == "calibrated"


# --------------------------------------------------------------------------- the other rules


def test_realtime_arithmetic_is_a_paper_inconsistency_with_the_numbers():
    spec = next(c for c in CLAIMS["claims"] if c["id"] == "realtime_arithmetic")
    v = _one(spec, [{}])
    assert v["class"] == "paper inconsistency" and v["check"] == "inconsistent"
    assert v["mean"] == pytest.approx(49.5) and "49.5 s" in v["reason"] and "5 s clip" in v["reason"]
    fits = _one({**spec, "paper_numbers": {"seconds_per_frame": 0.03, "frames": 150, "clip_seconds": 5}}, [{}])
    assert fits["check"] == "consistent"


def test_em_convergence_is_by_construction_and_its_check_still_shows():
    spec = next(c for c in CLAIMS["claims"] if c["id"] == "em_converges")
    assert spec["evidence"] == "by_construction"
    ok = _one(spec, _reps(em_converged=[1] * 6))
    assert ok["class"] == "by construction" and ok["verdict"] == "not applicable" and ok["check"] == "holds"
    v = _one(spec, _reps(em_converged=[1, 1, 0, 1, 1, 1]))
    assert v["check"] == "fails" and "5/6" in v["reason"]
    assert _one({**spec, "evidence": "measured"}, _reps(em_converged=[1, 1, 0, 1, 1, 1]))["verdict"] == "not reproduced"


def test_robot_tasks_are_not_comparable_and_pool_the_episodes():
    """The committed robot claim: a simulated arm with scripted skills, never evidence; its check
    pools the episodes (8/8 cannot show >= 95 %, 80 can, half failing fails)."""
    spec = next(c for c in CLAIMS["claims"] if c["id"] == "robot_executes_tasks")
    one = lambda k, n: _one(spec, [{"task_success_rate": k / n, "task_success_count": k, "task_success_videos": n}])
    assert {one(k, n)["class"] for k, n in ((8, 8), (80, 80), (4, 8))} == {"not comparable"}
    assert [one(k, n)["check"] for k, n in ((80, 80), (4, 8))] == ["holds", "fails"]
    assert one(80, 80)["verdict"] == "not applicable" and "scripted skills" in spec["note"]
    measured = {**spec, "evidence": "measured"}
    mone = lambda k, n: _one(measured, [{"task_success_rate": k / n, "task_success_count": k, "task_success_videos": n}])
    assert [mone(8, 8)["verdict"], mone(80, 80)["verdict"], mone(4, 8)["verdict"]] == [
        "inconclusive", "reproduced", "not reproduced"]


def _axis_reps(shares, n=6, prefix="p", gesture="push"):
    rng = np.random.default_rng(0)
    return [{f"{prefix}_{gesture}_{a}": s + rng.normal(0, 0.005) for a, s in shares.items()} for _ in range(n)]


def test_dominant_axes_margins():
    push_z = {"id": "pz", "metric": "p", "rule": "dominant_axes", "gesture": "push", "axes": ["z"]}
    assert _one(push_z, _axis_reps({"x": 0.1, "y": 0.2, "z": 0.7}))["verdict"] == "reproduced"
    v = _one(push_z, _axis_reps({"x": 0.5, "y": 0.3, "z": 0.2}))
    assert v["verdict"] == "not reproduced" and v["mean"] == pytest.approx(0.2 - 0.5, abs=0.02)
    # Fig. 6 compares x and y only: z is renormalised away
    push_y = {**push_z, "axes": ["y"], "among": ["x", "y"]}
    v = _one(push_y, _axis_reps({"x": 0.1, "y": 0.3, "z": 0.6}))
    assert v["verdict"] == "reproduced" and v["mean"] == pytest.approx(0.75 - 0.25, abs=0.03)
    # every axis dominant: each must carry at least half its equal share
    uniform = {**push_z, "axes": ["x", "y", "z"]}
    assert _one(uniform, _axis_reps({"x": 0.3, "y": 0.4, "z": 0.3}))["verdict"] == "reproduced"
    assert _one(uniform, _axis_reps({"x": 0.05, "y": 0.5, "z": 0.45}))["verdict"] == "not reproduced"
    with pytest.raises(ConfigError, match="dominant_axes"):
        judge_claims([{**push_z, "axes": ["w"]}], [{}])


def test_axis_shares_from_features():
    X = np.zeros((3, 21, 3))
    X[0, :, 2] = 1.0  # push: all z
    X[1, :, 0], X[1, :, 1] = 1.0, 3.0  # wave: x 1/4, y 3/4
    X[2, :, :] = 0.0  # a static wave video: left out of the mean
    shares = axis_shares(X, ["push", "wave", "wave"])
    assert shares["push"] == {"x": 0.0, "y": 0.0, "z": 1.0}
    assert shares["wave"] == pytest.approx({"x": 0.25, "y": 0.75, "z": 0.0})
    m = axis_share_metrics(X, ["push", "wave", "wave"], prefix="axis_share_train")
    assert m["axis_share_train_wave_y"] == pytest.approx(0.75) and len(m) == 6
    still = axis_shares(np.zeros((1, 21, 3)), ["pick"])
    assert still["pick"] == {"x": None, "y": None, "z": None}
    from repro.errors import DataError

    with pytest.raises(DataError, match="shape"):
        axis_shares(np.zeros((2, 21)), ["a", "b"])
    with pytest.raises(DataError, match="non-negative"):
        axis_shares(-np.ones((1, 21, 3)), ["a"])


# --------------------------------------------------------------------------- documents and config


def test_every_rule_and_class_is_documented_and_every_committed_claim_uses_them():
    for c in CLAIMS["claims"]:
        assert c["rule"] in RULE_DOCS, c["id"]
        assert c.get("evidence", "measured").replace("_", " ") in EVIDENCE_CLASSES, c["id"]
    assert set(CLASS_DOCS) == set(EVIDENCE_CLASSES)
    assert "not applicable" in VERDICTS and "no detectable difference" in VERDICTS


def test_interpretations_are_complete_and_referenced_ablations_exist():
    check_interpretation_refs(CLAIMS["claims"], INTERPRETATIONS)
    ids = {i["id"] for i in INTERPRETATIONS}
    assert {"baseline_kmeans_on_same_points", "front_end_landmarks", "z_convention", "normalisation_zscore",
            "component_mapping", "vote_tie_rule", "em_restarts"} <= ids
    for item in INTERPRETATIONS:
        if item["ablation"] is not None:
            assert (ROOT / "conf" / "experiment" / f"{item['ablation']}.yaml").is_file(), item["id"]
    with pytest.raises(ConfigError, match="claim 'w': interpretations \\['nope'\\]"):
        check_interpretation_refs([{**WITHIN, "interpretations": ["nope"]}], INTERPRETATIONS)
    with pytest.raises(ConfigError, match="missing \\['our_reading'\\]"):
        check_interpretation_refs([], [{**INTERPRETATIONS[0], "our_reading": ""}])


def test_claims_yaml_composes_with_its_schema():
    from conftest import compose
    from repro.config import as_plain

    paper = as_plain(compose("run", []).paper)
    assert [c["id"] for c in paper["claims"]] == [c["id"] for c in CLAIMS["claims"]]
    assert len(paper["interpretations"]) == len(INTERPRETATIONS) and paper["min_replicates"] == 5
    fig4 = next(c for c in paper["claims"] if c["id"] == "fig4_push_axes")
    assert fig4["evidence_by_source"]["synthetic"] == "by construction"
    verdicts = evaluate_claims(paper["claims"], {"n_train_videos": 80})
    assert {v["id"]: v["class"] for v in verdicts}["train_videos"] == "by construction"


def test_claims_markdown_shows_every_claim_class_rule_and_interpretation():
    verdicts = judge_claims(CLAIMS["claims"], [{"silhouette_train": 0.6}], calibrated=["table3_silhouette_proposed"])
    text = claims_markdown(verdicts, interpretations=INTERPRETATIONS)
    for c in CLAIMS["claims"]:
        assert f"`{c['id']}`" in text
    assert "| calibrated |" in text and "measured claims:" in text
    assert RULE_DOCS["predictive"] in text and "## Interpretations" in text
    assert "`em_restarts`" in text and "experiment=ablation_restarts" in text


def test_rate_at_least_pools_trials_and_needs_enough_of_them():
    """Robot episodes: 8/8 cannot show >= 95 % (Wilson lower bound 0.68), 200/200 can, 5/10 fails."""
    from repro.claims import judge_claims

    spec = {"id": "robot", "statement": "", "source": "", "metric": "task_success_rate", "rule": "rate_at_least",
            "evidence": "measured", "paper_value": 1.0, "tolerance": 0.05, "min_replicates": 1,
            "successes_metric": "task_success_count", "trials_metric": "task_success_videos"}

    def verdict(k, n):
        [v] = judge_claims([spec], [{"task_success_rate": k / n, "task_success_count": k, "task_success_videos": n}])
        return v["verdict"]

    assert verdict(8, 8) == "inconclusive"
    assert verdict(200, 200) == "reproduced"
    assert verdict(5, 10) == "not reproduced"


# --------------------------------------------------------------------------- the ledger


def test_the_ledger_has_the_missing_claims_and_the_corrected_classes():
    by_id = {c["id"]: c for c in CLAIMS["claims"]}
    assert by_id["em_converges"]["evidence"] == "by_construction"
    assert by_id["robot_executes_tasks"]["evidence"] == "not_comparable"
    assert "person-variability knob" in by_id["realtime_accuracy"]["note"]
    for cid in ("table3_silhouette_proposed", "table3_silhouette_baseline", "table4_silhouette_proposed",
                "table4_silhouette_baseline"):
        assert by_id[cid]["rule"] == "predictive", cid
    for cid, margin in (("table3_proposed_beats_baseline", 0.0163), ("table4_proposed_beats_baseline", 0.0236),
                        ("test_silhouette_above_train", 0.0093)):
        a, b = by_id[cid]["margin_from"]
        assert by_id[a]["paper_value"] - by_id[b]["paper_value"] == pytest.approx(margin), cid
    assert by_id["training_accuracy"]["metric"] == "accuracy_train" and by_id["training_accuracy"]["interpretations"]
    assert by_id["fig5_training_clusters"]["source"].startswith("Fig. 5")
    assert by_id["modest_computational_cost"]["evidence"] == "not_comparable"
    rng = by_id["realtime_range_vs_count"]
    assert rng["evidence"] == "paper_inconsistency" and rng["interpretations"] == ["realtime_range_reading"]
    v = _one(rng, [{}])
    assert v["check"] == "inconsistent" and "94 % = 47/50" in v["reason"] and "48/50 = 96 %" in v["reason"]
    same = _one({**rng, "paper_numbers": {"range_low": 0.96, "range_high": 0.96, "successes": 48, "trials": 50}}, [{}])
    assert same["check"] == "consistent"


def test_the_calibrated_preset_labels_only_the_claim_its_search_targets():
    """repro calibrate bisects the GMM's training silhouette (the first calibrated claim): the
    baseline's Table III score was never a target, so it stays a measured, out-of-sample claim."""
    from conftest import compose

    cfg = compose("run", ["data=paper_calibrated"])
    assert list(cfg.data.calibrated_claims) == ["table3_silhouette_proposed"]
    assert list(compose("calibrate", []).calibrate.calibrated_claims) == ["table3_silhouette_proposed"]


def test_a_non_evidence_claims_check_reads_the_verdicts_statistic():
    values = list(np.random.default_rng(2).normal(0.5, 0.1, 20))
    measured = _one(PREDICTIVE, _reps(s=values))
    calibrated = _one(PREDICTIVE, _reps(s=values), calibrated=["p"])
    assert calibrated["verdict"] == "not applicable" and calibrated["check"] == measured["verdict"]
    assert calibrated["p_holm"] is None and measured["p_holm"] == pytest.approx(measured["p_value"])
