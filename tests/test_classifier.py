"""GestureGMMClassifier: mapping, voting, ties, validation, persistence, backends."""
from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.utils._param_validation import InvalidParameterError

from repro import GestureGMMClassifier
from repro.errors import DataError, ModelError
from repro.model import em
from repro.model.em import COVARIANCE_TYPES
from repro.model.voting import count_votes, majority_decision, map_components


def _toy(seed=0, n_per=10, landmarks=21):
    """Two well separated clusters; class 'b' videos are around +10, class 'a' around 0."""
    rng = np.random.default_rng(seed)
    a = rng.normal(0.0, 0.3, (n_per, landmarks, 3))
    b = rng.normal(10.0, 0.3, (n_per, landmarks, 3))
    return np.concatenate([a, b]), np.array(["a"] * n_per + ["b"] * n_per)


@pytest.mark.parametrize("backend", ["paper", "sklearn"])
def test_two_cluster_toy_maps_and_votes_correctly(backend):
    X, y = _toy()
    clf = GestureGMMClassifier(backend=backend, random_state=0).fit(X, y)
    assert list(clf.classes_) == ["a", "b"]
    # the component with the larger mean is 'b', whichever index EM gave it
    assert clf.classes_[clf.mapping_[np.argmax(clf.means_[:, 0])]] == "b"
    assert (clf.predict(X) == y).all()
    np.testing.assert_array_equal(clf.vote_counts(X[:1]), [[21, 0]])
    mixed = X[:1].copy()
    mixed[0, :8] += 10.0  # 8 landmarks look like 'b', 13 like 'a'
    assert clf.predict(mixed)[0] == "a"
    np.testing.assert_array_equal(clf.vote_counts(mixed), [[13, 8]])
    np.testing.assert_allclose(clf.predict_proba(mixed), [[13 / 21, 8 / 21]])


def test_tie_goes_to_larger_summed_log_responsibility():
    X, y = _toy(landmarks=2)
    clf = GestureGMMClassifier(random_state=0).fit(X, y)
    tie = np.array([[[0.0, 0.0, 0.0], [10.0, 10.0, 10.0]]])  # one vote each
    np.testing.assert_array_equal(clf.vote_counts(tie), [[1, 1]])
    # both landmarks are certain of their own class; push the 'a' one towards the boundary so
    # that its log-responsibility for 'b' rises while the 'b' landmark stays certain
    tie[0, 0] = 4.0
    counts = clf.vote_counts(tie)
    assert counts.tolist() == [[1, 1]]
    summed = clf.class_log_resp(tie).sum(axis=1)[0]
    assert clf.predict(tie)[0] == clf.classes_[np.argmax(summed)]


def test_majority_decision_rules():
    counts = np.array([[3, 3, 1], [0, 5, 5], [2, 1, 0]])
    assert majority_decision(counts).tolist() == [0, 1, 0]
    tie_break = np.array([[-5.0, -1.0, 0.0], [0.0, -9.0, -2.0], [-1.0, 0.0, 0.0]])
    assert majority_decision(counts, tie_break).tolist() == [1, 2, 0]


def test_hungarian_versus_majority_mapping():
    # component 0 and 1 both hold mostly class 0; Hungarian must give one of them class 1
    contingency = np.array([[10, 8, 0], [9, 1, 0], [0, 0, 7]])
    assert map_components(contingency, "majority").tolist() == [0, 0, 2]
    assert map_components(contingency, "hungarian").tolist() == [1, 0, 2]
    # more components than classes: the leftover takes its majority class
    extra = np.array([[5, 0], [0, 5], [3, 1]])
    assert map_components(extra, "hungarian").tolist() == [0, 1, 0]


def test_count_votes_ignores_unmapped():
    assert count_votes(np.array([[0, 1, 1, -1]]), 3).tolist() == [[1, 2, 0]]


def test_sum_log_prob_voting():
    X, y = _toy()
    clf = GestureGMMClassifier(voting="sum_log_prob", random_state=0).fit(X, y)
    assert (clf.predict(X) == y).all()
    proba = clf.predict_proba(X)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)


def test_video_granularity_uses_one_point_per_video():
    X, y = _toy(landmarks=3)
    clf = GestureGMMClassifier(granularity="videos", covariance_type="diag", random_state=0).fit(X, y)
    assert clf.means_.shape == (2, 9)
    assert clf.predict_log_resp(X).shape == (20, 1, 2)
    assert (clf.predict(X) == y).all()


def test_parameter_validation_is_sklearn_style():
    X, y = _toy()
    with pytest.raises(InvalidParameterError, match="covariance_type"):
        GestureGMMClassifier(covariance_type="fulll").fit(X, y)
    with pytest.raises(InvalidParameterError, match="n_components"):
        GestureGMMClassifier(n_components=0).fit(X, y)


def test_unknown_covariance_type_fails_at_fit_with_one_line_naming_value_and_options():
    X, y = _toy()
    with pytest.raises(InvalidParameterError) as info:
        GestureGMMClassifier(covariance_type="fulll").fit(X, y)
    message = str(info.value)
    assert "\n" not in message
    assert "'fulll'" in message
    assert all(f"'{t}'" in message for t in COVARIANCE_TYPES)


def test_covariance_type_is_checked_once_per_em_run_not_per_iteration(monkeypatch):
    X, y = _toy()
    calls = []
    checked = em.check_covariance_type
    monkeypatch.setattr(em, "check_covariance_type", lambda t: calls.append(t) or checked(t))
    clf = GestureGMMClassifier(n_init=3, tol=0.0, max_iter=6, random_state=0)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        clf.fit(X, y)
    assert clf.n_iter_ == 6
    assert calls == ["full"] * 3  # fit_em's boundary, once per start; the loop does not check


@pytest.mark.parametrize("step", ["m_step", "precision_cholesky", "log_gaussian_prob"])
def test_per_iteration_steps_still_refuse_an_unknown_covariance_type(step):
    X = np.random.default_rng(0).normal(size=(20, 3))
    resp = np.full((20, 2), 0.5)
    call = {
        "m_step": lambda: em.m_step(X, resp, reg_covar=1e-6, covariance_type="fulll"),
        "precision_cholesky": lambda: em.precision_cholesky(np.ones((2, 3)), "fulll"),
        "log_gaussian_prob": lambda: em.log_gaussian_prob(X, np.zeros((2, 3)), np.ones((2, 3)), "fulll"),
    }[step]
    with pytest.raises(ModelError, match=r"covariance_type must be one of .*'fulll'"):
        call()


def test_bad_inputs_are_clear_errors():
    X, y = _toy()
    with pytest.raises(DataError, match="shape.*VarianceFeatures"):  # raw clips, not features
        GestureGMMClassifier().fit(X[:, None], y)
    bad = X.copy()
    bad[3, 2, 1] = np.nan
    with pytest.raises(DataError, match="NaN"):
        GestureGMMClassifier().fit(bad, y)
    with pytest.raises(ModelError, match="exceeds the number of points"):
        GestureGMMClassifier(n_components=25, granularity="videos").fit(X, y)
    with pytest.raises(ModelError, match="distinct"):
        GestureGMMClassifier(n_components=3).fit(np.zeros((4, 1, 3)), ["a", "b", "a", "b"])
    with pytest.raises(ModelError, match="requires y to be passed"):
        GestureGMMClassifier().fit(X)
    clf = GestureGMMClassifier(random_state=0).fit(X, y)
    with pytest.raises(DataError, match="landmarks"):
        clf.predict(X[:, :5])


def test_without_labels_classes_are_components():
    X, _ = _toy()
    clf = GestureGMMClassifier(n_components=2, random_state=0).fit(X)
    assert list(clf.classes_) == [0, 1]
    assert len(set(clf.predict(X))) == 2


def test_json_round_trip_predicts_identically(tmp_path):
    X, y = _toy()
    clf = GestureGMMClassifier(random_state=0).fit(X, y)
    path = tmp_path / "model.json"
    path.write_text(json.dumps(clf.to_dict()))
    back = GestureGMMClassifier.from_dict(json.loads(path.read_text()))
    np.testing.assert_array_equal(back.predict(X), clf.predict(X))
    np.testing.assert_allclose(back.predict_log_resp(X), clf.predict_log_resp(X), atol=1e-12)


@pytest.mark.parametrize("covariance_type", ["full", "diag", "spherical", "tied"])
def test_backends_agree_on_real_features(covariance_type):
    from repro.features import PointNormaliser, landmark_features
    from repro.synth import GeneratorConfig, SplitPlan, generate

    data = generate(GeneratorConfig(n_frames=60, splits=SplitPlan(people_persons=0)), seed=1)
    train = (data.meta["split"] == "train").to_numpy()
    f = landmark_features(data.landmarks)
    z = PointNormaliser().fit(f[train]).transform(f)
    y = data.meta["gesture"].to_numpy()
    common = dict(covariance_type=covariance_type, random_state=3, n_init=2, tol=1e-6)
    paper = GestureGMMClassifier(backend="paper", **common).fit(z[train], y[train])
    sk = GestureGMMClassifier(backend="sklearn", **common).fit(z[train], y[train])
    np.testing.assert_allclose(paper.log_likelihood_trace_, sk.log_likelihood_trace_, atol=1e-6)
    # n_init=2 may pick either of two equally good (label-permuted) optima: compare the
    # mixture up to the order of its components, and the decisions exactly.
    order_p, order_s = np.lexsort(paper.means_.T), np.lexsort(sk.means_.T)
    np.testing.assert_allclose(paper.means_[order_p], sk.means_[order_s], atol=1e-5)
    np.testing.assert_allclose(paper.weights_[order_p], sk.weights_[order_s], atol=1e-6)
    np.testing.assert_array_equal(paper.mapping_[order_p], sk.mapping_[order_s])
    np.testing.assert_array_equal(paper.predict(z), sk.predict(z))


def _three_clusters(n_per=6, landmarks=21):
    """Three far-apart clusters; an EM start that puts two seeds in one cluster stays there
    (two components share that cluster, one covers the other two): a known bad optimum."""
    rng = np.random.default_rng(1)
    centres = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [0.0, 20.0, 0.0]])
    X = np.concatenate([c + rng.normal(0.0, 0.5, (n_per, landmarks, 3)) for c in centres])
    return X, np.repeat(np.array(["a", "b", "c"]), n_per)


def _bad_seed(X, y, backend="paper"):
    """First seed whose single random_from_data start lands in the bad optimum."""
    good = GestureGMMClassifier(backend=backend, init_params="kmeans", random_state=0).fit(X, y).lower_bound_
    for seed in range(200):
        one = GestureGMMClassifier(backend=backend, init_params="random_from_data", n_init=1,
                                   random_state=seed).fit(X, y)
        if one.lower_bound_ < good - 0.5:
            return seed, one, good
    raise AssertionError("no start fell into the bad optimum")


@pytest.mark.parametrize("backend", ["paper", "sklearn"])
def test_several_em_starts_escape_a_known_bad_optimum(backend):
    X, y = _three_clusters()
    seed, one, good = _bad_seed(X, y, backend)
    # the single start is stuck: a gesture is lost and the likelihood says so
    assert one.n_worse_starts_ == 0 and one.start_log_likelihoods_.shape == (1,)
    assert (one.predict(X) == y).mean() < 1.0
    many = GestureGMMClassifier(backend=backend, init_params="random_from_data", n_init=10,
                                random_state=seed).fit(X, y)
    # same first draw, so the first start is the stuck one; the best of ten escapes it
    assert many.start_log_likelihoods_.shape == (10,)
    assert many.start_log_likelihoods_[0] == pytest.approx(one.lower_bound_, abs=1e-12)
    assert many.lower_bound_ == pytest.approx(good, abs=1e-3)
    assert many.lower_bound_ == pytest.approx(many.start_log_likelihoods_.max(), abs=1e-12)
    assert many.best_start_ != 0 and many.n_worse_starts_ >= 1
    assert many.n_worse_starts_ == int(np.sum(many.start_log_likelihoods_ < many.lower_bound_ - 0.01))
    assert (many.predict(X) == y).all()


def test_em_start_records_survive_the_json_round_trip():
    X, y = _three_clusters()
    clf = GestureGMMClassifier(init_params="random_from_data", n_init=4, random_state=3).fit(X, y)
    back = GestureGMMClassifier.from_dict(json.loads(json.dumps(clf.to_dict())))
    np.testing.assert_array_equal(back.start_log_likelihoods_, clf.start_log_likelihoods_)
    assert (back.n_worse_starts_, back.best_start_) == (clf.n_worse_starts_, clf.best_start_)
    state = clf.to_dict()
    del state["start_log_likelihoods"]
    with pytest.raises(ModelError, match="start_log_likelihoods"):
        GestureGMMClassifier.from_dict(state)


# --------------------------------------------------------------------------- ties by rule, not last bits


def test_a_start_better_only_in_the_last_bits_does_not_replace_the_first():
    from repro.model.starts import START_TIE_TOLERANCE_IN_TOL, best_start, start_tie_tolerance

    tol = 1e-3
    lls = np.array([0.3835863819694493, 0.3835863819694495, 0.3835863819689111])  # one optimum, three paths
    assert best_start(lls, tol) == 0  # np.argmax says 1
    gap = start_tie_tolerance(tol, lls[0])
    assert gap == pytest.approx(START_TIE_TOLERANCE_IN_TOL * tol) and gap < 1e-3 * tol
    assert best_start(np.array([0.5, 0.5 + 0.5 * gap, 0.5 + 2 * gap, 0.5 + 2.5 * gap]), tol) == 2
    assert best_start(np.array([-3.0, -1.0, -2.0]), tol) == 1  # a real difference still wins
    # tol=0 (EM to max_iter) and a large log-likelihood: the relative floor still holds
    big = 250.0
    assert best_start(np.array([big, big * (1 + 1e-15)]), 0.0) == 0
    assert best_start(np.array([big, big * (1 + 1e-6)]), 0.0) == 1


def _permuting(monkeypatch, order):
    """Make the classifier's EM return its best start with the components in ``order``."""
    from repro.model import classifier, starts

    real = starts.best_of_starts

    def permuted(*args, covariance_type, **kw):
        best, lls, index = real(*args, covariance_type=covariance_type, **kw)
        return starts.permute_components(best, np.asarray(order), covariance_type), lls, index

    monkeypatch.setattr(classifier, "best_of_starts", permuted)


@pytest.mark.parametrize("backend", ["paper", "sklearn"])
@pytest.mark.parametrize("covariance_type", COVARIANCE_TYPES)
def test_equal_fits_give_equal_models_whatever_order_em_labels_them(backend, covariance_type, monkeypatch):
    """Two starts that reach one optimum with permuted labels give the same model.json; the
    components come in the canonical order (by mapped class)."""
    X, y = _three_clusters()
    params = dict(backend=backend, covariance_type=covariance_type, n_init=3, random_state=0)
    reference = GestureGMMClassifier(**params).fit(X, y)
    assert reference.mapping_.tolist() == [0, 1, 2]  # by mapped class
    state = json.dumps(reference.to_dict())
    for order in ([1, 2, 0], [2, 1, 0], [0, 2, 1]):
        with monkeypatch.context() as m:
            _permuting(m, order)
            permuted = GestureGMMClassifier(**params).fit(X, y)
        assert json.dumps(permuted.to_dict()) == state, order
        np.testing.assert_array_equal(permuted.predict_components(X), reference.predict_components(X))


def test_extra_and_unmapped_components_sort_after_by_mean():
    from repro.model.voting import canonical_order

    means = np.array([[5.0, 0.0], [1.0, 2.0], [1.0, 1.0], [0.0, 9.0], [-1.0, 0.0]])
    mapping = np.array([1, 0, 1, -1, -1])
    # class 0, then class 1 (two components: by mean, first coordinate first), then unmapped by mean
    assert canonical_order(means, mapping).tolist() == [1, 2, 0, 4, 3]
    # a last-bit difference in a coordinate does not decide: the next coordinate does
    noisy = np.array([[1.0 + 1e-15, 1.0], [1.0, 2.0]])
    assert canonical_order(noisy).tolist() == [0, 1]
    assert canonical_order(noisy[::-1]).tolist() == [1, 0]


def test_near_ties_in_an_argmax_go_to_the_earlier_candidate():
    from repro.model.voting import first_max

    values = np.array([[-0.7, -0.7 * (1 + 1e-15), -5.0], [-0.7 * (1 + 1e-15), -0.7, -5.0],
                       [-3.0, -1.0, -2.0], [-np.inf, -np.inf, -np.inf]])
    assert first_max(values, axis=1).tolist() == [0, 0, 1, 0]  # np.argmax says [0, 1, 1, 0]
    counts = np.array([[2, 2, 1]])
    tie_break = np.array([[-10.0 * (1 + 1e-15), -10.0, -1.0]])
    assert majority_decision(counts, tie_break).tolist() == [0]  # the earlier of the tied classes
    assert majority_decision(counts, np.array([[-10.0, -9.0, -1.0]])).tolist() == [1]
