"""repro.evaluation.stats, hypothesis_tests, predictive and replicate_keys: intervals and tests from scipy.stats."""
import math

import numpy as np
import pytest
from scipy import stats as st

from repro.evaluation import hypothesis_tests, predictive, replicate_keys, stats


def test_mean_interval_is_the_student_t_interval():
    x = [0.61, 0.64, 0.58, 0.70, 0.66]
    m = stats.mean_interval(x)
    half = st.t.ppf(0.975, 4) * np.std(x, ddof=1) / math.sqrt(5)
    assert m.n == 5 and m.mean == pytest.approx(np.mean(x))
    assert (m.low, m.high) == pytest.approx((np.mean(x) - half, np.mean(x) + half))


def test_mean_interval_clips_bounded_scores_and_needs_two_values():
    m = stats.mean_interval([1.0, 1.0, 0.9], bounds=stats.metric_bounds("accuracy_test"))
    assert m.high == 1.0 and m.low < 0.9
    one = stats.mean_interval([0.5, None, float("nan")])
    assert (one.mean, one.low, one.high, one.n) == (0.5, None, None, 1)
    assert stats.mean_interval([]).mean is None


def test_metric_bounds_by_name():
    assert stats.metric_bounds("silhouette_test") == (-1.0, 1.0)
    assert stats.metric_bounds("baseline_kmeans_accuracy_people") == (0.0, 1.0)
    assert stats.metric_bounds("task_success_rate") == (0.0, 1.0)
    assert stats.metric_bounds("nmi_train") == (0.0, 1.0)
    assert stats.metric_bounds("recognition_time_s_per_frame") is None
    assert stats.metric_bounds("em_lower_bound") is None


def test_wilson_interval_of_48_of_50():
    assert stats.proportion_interval(48, 50) == pytest.approx((0.8654, 0.9890), abs=1e-4)
    assert stats.proportion_interval(0, 0) == (None, None)
    with pytest.raises(ValueError):
        stats.proportion_interval(51, 50)


def test_fisher_separates_200_of_200_from_48_of_50():
    assert stats.fisher_two_proportions(48, 50, 200, 200) == pytest.approx(0.0394, abs=1e-3)
    assert stats.fisher_two_proportions(48, 50, 192, 200) > 0.5


def test_paired_difference_centred_on_zero_is_not_significant():
    rng = np.random.default_rng(0)
    a = rng.normal(0.6, 0.05, 20)
    b = a + rng.normal(0, 0.01, 20) * np.where(np.arange(20) % 2, 1, -1)
    d = hypothesis_tests.paired_difference(list(a), list(b))
    assert d.low < 0 < d.high and d.p_value > 0.05
    shifted = hypothesis_tests.paired_difference(list(a + 0.05), list(a + rng.normal(0, 0.01, 20)))
    assert shifted.low > 0 and shifted.p_value < 0.001 and shifted.n_positive == 20


def test_paired_difference_all_ties():
    d = hypothesis_tests.paired_difference([0.5, 0.5, 0.5], [0.5, 0.5, 0.5])
    assert d.n_ties == 3 and d.p_value == 1.0 and d.effect_size is None


def test_predictive_interval_of_50_tests():
    low, high = predictive.binomial_predictive_interval(199, 200, 50)
    assert high == 50 and low >= 47
    assert predictive.binomial_predictive_interval(160, 200, 50)[1] < 48


def test_cluster_bootstrap_is_wider_than_point_bootstrap_for_clustered_data():
    rng = np.random.default_rng(1)
    person = np.repeat(np.arange(8), 21)
    values = rng.normal(0, 1, 8)[person] + rng.normal(0, 0.05, person.size)
    lo, hi = stats.cluster_bootstrap_interval(values, person, seed=0)
    naive = st.bootstrap((values,), np.mean, rng=np.random.default_rng(0), method="percentile").confidence_interval
    assert hi - lo > 3 * (naive.high - naive.low)
    assert stats.cluster_bootstrap_interval(values, np.zeros(values.size)) == (None, None)


def test_replicates_are_declared_patterns():
    group, rep = replicate_keys.split_replicates(["seed=3", "model.seed=2", "features=std"])
    assert group == ("features=std",) and rep == ("model.seed=2", "seed=3")
    group, rep = replicate_keys.split_replicates(["data.path=a.csv", "features=std"], ("seed", "data.path"))
    assert group == ("features=std",) and rep == ("data.path=a.csv",)
    assert replicate_keys.parse_override("+model.seed=4") == ("model.seed", "4")
    assert replicate_keys.normalise_overrides("b=2 a=1") == ("a=1", "b=2")


def test_two_sample_distance_is_scipys_on_finite_values():
    a = np.array([0.0, 1.0, 2.0, np.nan, 3.0])
    b = np.array([1.0, 2.0, 3.0, 4.0, np.inf])
    d = stats.two_sample_distance(a, b)
    assert d.wasserstein == pytest.approx(1.0) and d.ks == pytest.approx(0.25)
    assert d.ks_pvalue == pytest.approx(st.ks_2samp([0, 1, 2, 3], [1, 2, 3, 4]).pvalue)
    assert (d.median_a, d.median_b, d.n_a, d.n_b) == (1.5, 2.5, 4, 4)
    empty = stats.two_sample_distance([], b)
    assert math.isnan(empty.wasserstein) and empty.n_a == 0 and empty.median_b == 2.5


def test_predictive_check_counts_with_the_small_sample_correction():
    x = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    chk = predictive.predictive_check(x, 0.25)
    assert (chk.n_at_or_below, chk.n_at_or_above, chk.n) == (2, 7, 9)
    assert chk.p_value == pytest.approx(2 * (1 + 2) / 10) and chk.p_floor == pytest.approx(0.2)
    assert (chk.low, chk.high) == (None, None)  # 9 replicates cannot reach p <= 0.05
    tie = predictive.predictive_check(x, 0.1)
    assert (tie.n_at_or_below, tie.n_at_or_above) == (1, 9) and not tie.beyond_range


def test_count_check_is_scipys_betabinom_tails():
    c = predictive.count_predictive_check([190, 170, 199, 181, 160, 195], [200] * 6, 44, 50)
    dist = st.betabinom(50, c.fit.a, c.fit.b)
    assert c.p_value == pytest.approx(min(1, 2 * min(dist.cdf(44), dist.sf(43))))
    lo, hi = c.interval
    p = lambda j: min(1, 2 * min(dist.cdf(j), dist.sf(j - 1)))  # noqa: E731
    assert p(lo) > 0.05 and p(hi) > 0.05 and (lo == 0 or p(lo - 1) <= 0.05) and (hi == 50 or p(hi + 1) <= 0.05)
    with pytest.raises(ValueError, match="0 <= successes <= trials"):
        predictive.fit_betabinom([5], [4])


def test_paired_comparison_tost_is_two_one_sided_signed_rank_tests():
    rng = np.random.default_rng(3)
    d = rng.normal(0.002, 0.01, 15)
    c = hypothesis_tests.paired_comparison(list(d), [0.0] * 15, margin=0.02, delta=0.02)
    lo = st.wilcoxon(d + 0.02, zero_method="pratt", alternative="greater").pvalue
    hi = st.wilcoxon(d - 0.02, zero_method="pratt", alternative="less").pvalue
    assert c.p_equivalence == pytest.approx(max(lo, hi))
    assert c.p_value == pytest.approx(st.wilcoxon(d, zero_method="pratt").pvalue)
    assert c.share_at_margin == pytest.approx(float(np.mean(d >= 0.02)))


def test_holm_step_down():
    assert hypothesis_tests.holm([0.01, 0.04, 0.03, 0.2]) == pytest.approx([0.04, 0.09, 0.09, 0.2])
    assert hypothesis_tests.holm([None, None]) == [None, None] and hypothesis_tests.holm([]) == []
    assert hypothesis_tests.holm([0.5, 0.6]) == pytest.approx([1.0, 1.0])
