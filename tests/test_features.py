"""Per-landmark features against hand-computed cases, NaN handling and normalisation."""
from __future__ import annotations

import numpy as np
import pytest
from sklearn.pipeline import make_pipeline

from repro import GestureGMMClassifier, PointNormaliser, VarianceFeatures
from repro.errors import ConfigError, DataError
from repro.features import landmark_features, wrist_relative


def _clip(n_frames=10):
    """One video, landmark 3 moving along x as 0, 1, ..., n-1 cm; everything else still."""
    x = np.zeros((1, n_frames, 21, 3))
    x[0, :, 3, 0] = np.arange(n_frames) * 0.01
    x[0, :, 5, 2] = 0.5  # constant depth: zero variance
    return x


def test_variance_of_a_known_trajectory():
    f = landmark_features(_clip(10))
    assert f.shape == (1, 21, 3)
    # population variance of 0..9 cm: (n^2 - 1) / 12 cm^2
    assert f[0, 3, 0] == pytest.approx((100 - 1) / 12 * 1e-4, rel=1e-12)
    assert np.count_nonzero(f) == 1


def test_std_range_velocity_of_a_known_trajectory():
    x = _clip(10)
    assert landmark_features(x, kind="std")[0, 3, 0] == pytest.approx(np.sqrt(99 / 12) * 0.01)
    assert landmark_features(x, kind="range")[0, 3, 0] == pytest.approx(0.09)
    assert landmark_features(x, kind="velocity", fps=30.0)[0, 3, 0] == pytest.approx(0.3)  # 1 cm/frame


def test_nan_frames_are_left_out():
    x = _clip(10)
    x[0, [2, 7], 3, :] = np.nan
    kept = np.delete(np.arange(10) * 0.01, [2, 7])
    assert landmark_features(x)[0, 3, 0] == pytest.approx(kept.var(), rel=1e-12)
    assert landmark_features(x, kind="range")[0, 3, 0] == pytest.approx(0.09)
    # velocity only over consecutive valid frames: every step is still 1 cm
    assert landmark_features(x, kind="velocity", fps=30.0)[0, 3, 0] == pytest.approx(0.3)


def test_variance_matches_numpy_on_random_data():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(7, 50, 21, 3))
    np.testing.assert_allclose(landmark_features(x), x.var(axis=1), rtol=1e-12)
    x[rng.random(x.shape[:3]) < 0.1] = np.nan
    np.testing.assert_allclose(landmark_features(x), np.nanvar(x, axis=1), rtol=1e-10)


def test_too_few_valid_frames_names_the_video():
    x = _clip(10)
    x[0, 2:, 8, :] = np.nan
    with pytest.raises(DataError, match=r"video 'clip-a': landmark 8 \(index_tip\) has 2 valid frame"):
        landmark_features(x, min_valid_frames=3, video_ids=["clip-a"])


def test_nan_only_landmark_is_an_error_not_a_nan_feature():
    x = _clip(10)
    x[0, :, 0, :] = np.nan
    with pytest.raises(DataError, match="0 valid frame"):
        landmark_features(x)


@pytest.mark.parametrize("shape", [(10, 21, 3), (1, 10, 20, 3), (1, 1, 21, 3)])
def test_bad_shapes(shape):
    with pytest.raises(DataError):
        landmark_features(np.zeros(shape))


def test_unknown_kind():
    with pytest.raises(ConfigError, match="features.kind"):
        landmark_features(_clip(), kind="entropy")


def test_variance_ignores_time_order_temporal_does_not():
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.normal(size=(3, 40, 21, 3)), axis=1)
    reversed_ = x[:, ::-1]
    np.testing.assert_allclose(landmark_features(x), landmark_features(reversed_), rtol=1e-10)
    t, tr = landmark_features(x, kind="temporal"), landmark_features(reversed_, kind="temporal")
    assert t.shape == (3, 21, 9)
    assert not np.allclose(t, tr)
    # reversing maps segment s to S-1-s
    np.testing.assert_allclose(t[..., :3], tr[..., 6:9], atol=1e-10)


def test_wrist_relative_hides_pure_depth_motion():
    x = np.zeros((1, 20, 21, 3))
    x[0, :, :, 2] = 0.5 + np.linspace(0, 0.2, 20)[:, None]  # the whole hand moves towards z
    assert landmark_features(x)[0, :, 2].min() > 0
    rel = wrist_relative(x)
    assert np.all(rel[..., 0, 2] == 0)
    assert np.allclose(landmark_features(rel)[0, :, 2], 0.0)


def test_normaliser_uses_training_statistics_only():
    rng = np.random.default_rng(2)
    train = rng.normal(5.0, 2.0, size=(30, 21, 3))
    test = rng.normal(50.0, 1.0, size=(4, 21, 3))
    norm = PointNormaliser("zscore").fit(train)
    z = norm.transform(train).reshape(-1, 3)
    np.testing.assert_allclose(z.mean(axis=0), 0, atol=1e-12)
    np.testing.assert_allclose(z.std(axis=0), 1, atol=1e-12)
    expected = (test - train.reshape(-1, 3).mean(axis=0)) / train.reshape(-1, 3).std(axis=0)
    np.testing.assert_allclose(norm.transform(test), expected)


def test_normalisers():
    x = np.abs(np.random.default_rng(3).normal(size=(10, 21, 3))) + 1e-3
    robust = PointNormaliser("robust").fit(x)
    flat = x.reshape(-1, 3)
    np.testing.assert_allclose(robust.center_, np.median(flat, axis=0))
    assert np.array_equal(PointNormaliser("none").fit(x).transform(x), x)
    logz = PointNormaliser("log_zscore").fit(x).transform(x).reshape(-1, 3)
    np.testing.assert_allclose(logz.mean(axis=0), 0, atol=1e-12)
    with pytest.raises(ConfigError, match="non-negative"):
        PointNormaliser("log_zscore").fit(-x)


def test_constant_dimension_gets_unit_scale_not_nan():
    x = np.ones((5, 21, 3))
    out = PointNormaliser().fit(x).transform(x)
    assert np.all(np.isfinite(out)) and np.all(out == 0)


def test_sklearn_pipeline_on_raw_landmarks():
    from repro.synth import GeneratorConfig, SplitPlan, generate

    data = generate(GeneratorConfig(n_frames=60, splits=SplitPlan(train_persons=3, train_videos_per_gesture=6,
                                                                  test_persons=2, test_videos_per_gesture=2,
                                                                  people_persons=0)), seed=0)
    train = (data.meta["split"] == "train").to_numpy()
    y = data.meta["gesture"].to_numpy()
    pipe = make_pipeline(VarianceFeatures(), PointNormaliser(), GestureGMMClassifier(random_state=0))
    pipe.fit(data.landmarks[train], y[train])
    assert pipe.score(data.landmarks[train], y[train]) > 0.9
    assert set(pipe.predict(data.landmarks[~train])) <= set(y)
