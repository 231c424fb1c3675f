"""scikit-learn API of the estimators: NotFittedError, check_is_fitted, check_estimator."""
from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import check_estimator
from sklearn.utils.validation import check_is_fitted

from repro import GestureGMMClassifier, VarianceFeatures

# VarianceFeatures reads clips (n_videos, n_frames, 21, 3); scikit-learn's checks feed 2-D
# tables, so every check that fits or transforms one fails on the shape, and only those.
# GestureGMMClassifier reads a 2-D (n_samples, d) table as one landmark per sample and passes all.
VARIANCE_FEATURES_EXPECTED_FAILURES = {
    name: "needs 4-D landmark clips (n_videos, n_frames, 21, 3); the check passes a 2-D table"
    for name in (
        "check_fit_score_takes_y", "check_estimators_overwrite_params", "check_dont_overwrite_parameters",
        "check_estimators_fit_returns_self", "check_readonly_memmap_input", "check_n_features_in_after_fitting",
        "check_positive_only_tag_during_fit", "check_estimators_dtypes", "check_dtype_object",
        "check_estimators_empty_data_messages", "check_pipeline_consistency", "check_estimators_pickle",
        "check_f_contiguous_array_estimator", "check_transformer_data_not_an_array", "check_transformer_general",
        "check_transformer_preserve_dtypes", "check_transformers_unfitted_stateless",
        "check_methods_sample_order_invariance", "check_methods_subset_invariance", "check_fit2d_1sample",
        "check_fit2d_1feature", "check_dict_unchanged", "check_fit_idempotent", "check_fit_check_is_fitted",
        "check_n_features_in", "check_fit2d_predict1d",
    )
}


def _failures(estimator) -> dict[str, str]:
    results = check_estimator(estimator, on_fail=None)
    # a check's own assertion chains the estimator's error: keep both messages
    return {r["check_name"]: f"{r['exception']} <- {r['exception'].__context__}"
            for r in results if r["status"] == "failed"}


def test_classifier_passes_every_estimator_check():
    assert _failures(GestureGMMClassifier(random_state=0)) == {}


def test_variance_features_fails_only_the_listed_2d_checks_and_only_on_shape():
    failed = _failures(VarianceFeatures())
    assert set(failed) == set(VARIANCE_FEATURES_EXPECTED_FAILURES)
    for name, message in failed.items():
        assert "(n_videos, n_frames, 21, 3)" in message, (name, message)


def test_predict_before_fit_raises_not_fitted():
    X = np.random.default_rng(0).normal(size=(4, 21, 3))
    clf = GestureGMMClassifier()
    for method in (clf.predict, clf.predict_proba, clf.decide, clf.vote_counts):
        with pytest.raises(NotFittedError):
            method(X)


def test_variance_features_is_fitted_after_fit_and_records_the_clip_shape():
    clips = np.random.default_rng(0).normal(size=(3, 10, 21, 3))
    est = VarianceFeatures().fit(clips)
    check_is_fitted(est)
    assert est.clip_shape_ == (10, 21, 3)


def test_two_d_input_is_one_landmark_per_sample():
    rng = np.random.default_rng(0)
    X = np.concatenate([rng.normal(0, 0.1, (20, 3)), rng.normal(5, 0.1, (20, 3))])
    y = np.repeat(["a", "b"], 20)
    clf = GestureGMMClassifier(random_state=0).fit(X, y)
    assert clf.n_landmarks_ == 1 and clf.n_features_in_ == 3
    np.testing.assert_array_equal(clf.predict(X), y)
    np.testing.assert_array_equal(clf.predict(X), clf.predict(X[:, None, :]))


def test_feature_count_mismatch_names_both_counts():
    X = np.random.default_rng(0).normal(size=(8, 21, 3))
    clf = GestureGMMClassifier(n_components=2, random_state=0).fit(X)
    with pytest.raises(ValueError, match="X has 2 features, but GestureGMMClassifier is expecting 3"):
        clf.predict(X[:, :, :2])
