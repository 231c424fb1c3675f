"""Realism statistics on constructed sequences with known answers; the realism calibration."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from repro.errors import ConfigError, DataError
from repro.realism.statistics import (
    FINGER_BONES, HAND_SIZE_BONE, NOISE_STATISTICS, PALM_BONES, SEQUENCE_STATISTICS, STATISTICS, anatomy_spread,
    bone_cv_per_bone, compare, image_coordinates, missing_rate, missing_rate_se, retime, sequence_statistics, summary,
    tracked_segments,
)
from repro.realism.calibration import (
    KNOB_RANGES, SEARCH_SEED, SEEDS_PER_CANDIDATE, UNMATCHABLE, RealismKnobs, apply_knobs, apply_overrides,
    calibrate_realism,
)
from repro.realism.distance import (
    MATCHED, distance_to_real, objective, pooled_statistics, real_statistics, synthetic_statistics,
)
from repro.realism.preset import preset_text
from repro.synth.generate import GeneratorConfig
from repro.synth.persons import PersonDistribution
from repro.synth.sensor import SensorConfig


def rigid_hand() -> np.ndarray:
    """One noise-free hand pose (21, 3) of the generator, palm towards the camera."""
    from repro.synth.generate import SplitPlan, generate

    cfg = GeneratorConfig(difficulty=0.0, n_frames=2, splits=SplitPlan(train_persons=1, train_videos_per_gesture=1,
                                                                           test_videos_per_gesture=0, people_persons=0))
    return generate(cfg, seed=0, gestures=["wave"]).landmarks[0, 0]


def translated(hand: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """(1, t, 21, 3): ``hand`` moved by ``steps`` (t, 3)."""
    return (hand[None] + steps[:, None, :])[None]


def palm(hand: np.ndarray) -> float:
    a, b = HAND_SIZE_BONE
    return float(np.linalg.norm(hand[b, :2] - hand[a, :2]))


def test_rigid_hand_in_uniform_motion_has_no_bone_variation_and_no_jitter():
    hand = rigid_hand()
    t = 50
    steps = np.outer(np.arange(t), [0.002, -0.001, 0.0])  # constant velocity
    s = sequence_statistics(translated(hand, steps))
    assert s["bone_cv"][0] == pytest.approx(0.0, abs=1e-12)
    assert s["jitter"][0] == pytest.approx(0.0, abs=1e-12)
    assert s["dropout_rate"][0] == 0.0 and np.isnan(s["dropout_run"][0])
    # wrist range: the 5-95 % span of a uniform ramp is 0.9 of its length
    span = np.linalg.norm(steps[-1, :2] - steps[0, :2]) * 0.9
    assert s["wrist_travel"][0] == pytest.approx(span / palm(hand), rel=1e-9)
    tips = hand[[4, 8, 12, 16, 20], :2]
    spread = np.linalg.norm(np.diff(tips, axis=0), axis=1).mean() / palm(hand)
    assert s["finger_spread"][0] == pytest.approx(spread, rel=1e-9)


def test_white_noise_gives_the_rayleigh_median_jitter_and_positive_bone_cv():
    hand = rigid_hand()
    sd = 0.001
    rng = np.random.default_rng(5)
    clip = translated(hand, np.zeros((4000, 3))) + rng.normal(0.0, sd, (1, 4000, 21, 3))
    s = sequence_statistics(clip)
    h = np.median(np.linalg.norm(clip[0, :, 9, :2] - clip[0, :, 0, :2], axis=-1))
    assert s["jitter"][0] == pytest.approx(sd / h * np.sqrt(12 * np.log(2)), rel=0.03)
    assert s["bone_cv"][0] > 0.01
    # 3-D uses z as well: a larger second-difference norm
    assert sequence_statistics(clip, dims=3)["jitter"][0] > s["jitter"][0]


def test_bone_autocorrelation_separates_independent_from_persistent_error():
    hand = rigid_hand()
    rng = np.random.default_rng(2)
    t = 3000
    iid = translated(hand, np.zeros((t, 3))) + rng.normal(0.0, 1e-3, (1, t, 21, 3))
    # the same error, but persistent: an AR(1) process with coefficient 0.8 per frame
    ar = np.zeros((t, 21, 3))
    shocks = rng.normal(0.0, 1e-3 * np.sqrt(1 - 0.8**2), (t, 21, 3))
    for k in range(1, t):
        ar[k] = 0.8 * ar[k - 1] + shocks[k]
    persistent = translated(hand, np.zeros((t, 3))) + ar[None]
    assert abs(sequence_statistics(iid)["bone_autocorr"][0]) < 0.05
    assert sequence_statistics(persistent)["bone_autocorr"][0] == pytest.approx(0.8, abs=0.05)
    assert np.isnan(sequence_statistics(iid[:, :7])["bone_autocorr"][0])  # too short


def test_dropouts_runs_and_padding():
    hand = rigid_hand()
    clip = translated(hand, np.zeros((120, 3)))
    clip[0, [3, 4, 5, 10]] = np.nan  # runs of 3 and 1
    clip[0, 20, 7] = np.nan  # one landmark: the hand is incomplete, a run of 1
    clip[0, 100:] = np.nan  # padding after the clip's end
    s = sequence_statistics(clip, lengths=[100])
    assert s["dropout_rate"][0] == pytest.approx(5 / 100)
    assert s["dropout_run"][0] == pytest.approx((3 + 1 + 1) / 3)
    assert sequence_statistics(clip)["dropout_rate"][0] == pytest.approx(25 / 120)


def test_missing_rate_counts_only_clips_that_show_the_hand():
    """A clip that never shows the hand (rate 1, or undefined) is no dropout rate: the rate is the
    mean over the others, and a distance compares these rates, not the clips' distributions."""
    a = {"dropout_rate": np.array([0.0, 0.0, 0.1, 1.0, np.nan])}
    assert missing_rate(a) == pytest.approx(0.1 / 3)
    assert np.isnan(missing_rate({"dropout_rate": np.array([1.0, np.nan])}))
    # its standard error over the same clips: s.d. (ddof 1) of 0, 0, 0.1 over sqrt(3)
    assert missing_rate_se(a) == pytest.approx(np.std([0.0, 0.0, 0.1], ddof=1) / np.sqrt(3))
    assert np.isnan(missing_rate_se({"dropout_rate": np.array([0.1, 1.0, np.nan])}))
    zeros = {name: np.zeros(4) for name in STATISTICS}
    some = {**zeros, "dropout_rate": np.array([0.0, 0.0, 0.0, 0.04])}
    d = distance_to_real(zeros, {**some, "dropout_rate": np.array([0.0, 0.02, 1.0, 0.0])}, names=["dropout_rate"])
    assert d["dropout_rate"] == pytest.approx(0.02 / 3)
    # the same two sets by the Wasserstein distance of their per-clip values: the never-shown clip would count
    assert compare(zeros, {**some, "dropout_rate": np.array([0.0, 0.02, 1.0, 0.0])})["dropout_rate"].wasserstein > 0.25
    assert distance_to_real(some, zeros)["bone_cv"] == compare(some, zeros)["bone_cv"].wasserstein


def test_pooled_statistics_are_each_seeds_clips_concatenated():
    cfg = GeneratorConfig()
    pooled = pooled_statistics(cfg, seeds=[SEARCH_SEED + 3, SEARCH_SEED + 4], videos_per_gesture=3)
    one = [synthetic_statistics(cfg, seed=s, videos_per_gesture=3) for s in (SEARCH_SEED + 3, SEARCH_SEED + 4)]
    for name in STATISTICS:
        np.testing.assert_array_equal(pooled[name], np.concatenate([o[name] for o in one]))


def test_tracked_segments_cut_a_track_at_its_gaps():
    track = np.ones((30, 21, 2))
    track[5] = np.nan         # a gap: runs 0-4 (too short) and 6-19
    track[20:23, 4] = np.nan  # an incomplete hand is a gap too: runs 6-19 and 23-29 (too short at 8)
    seq, lengths = tracked_segments(track, min_frames=8)
    assert lengths.tolist() == [14] and seq.shape == (1, 14, 21, 2) and np.isfinite(seq).all()
    seq, lengths = tracked_segments(track, min_frames=5)
    assert lengths.tolist() == [5, 14, 7]
    with pytest.raises(DataError, match="track must have shape"):
        tracked_segments(np.ones((3, 20, 2)))


def test_bone_cv_per_bone_is_the_length_cv():
    hand = rigid_hand()
    clip = translated(hand, np.zeros((3, 3)))
    # stretch the index fingertip's last bone (DIP 7 -> TIP 8) in frame 0 and shrink it in frame 2
    d = hand[8] - hand[7]
    clip[0, 0, 8] = hand[7] + 1.1 * d
    clip[0, 2, 8] = hand[7] + 0.9 * d
    cv = bone_cv_per_bone(clip)[0]
    from repro.data.schema import BONES

    k = BONES.index((7, 8))
    assert cv[k] == pytest.approx(np.std([1.1, 1.0, 0.9]) / 1.0, rel=1e-9)
    assert np.allclose(np.delete(cv, k), 0.0, atol=1e-12)


def test_bad_shapes_and_lengths_are_data_errors():
    with pytest.raises(DataError, match="shape"):
        sequence_statistics(np.zeros((2, 5, 20, 3)))
    with pytest.raises(DataError, match="lengths"):
        sequence_statistics(np.zeros((2, 5, 21, 3)), lengths=[5, 6])


def test_real_statistics_blank_noise_statistics_of_interpolated_languages():
    import pandas as pd

    from repro.data.table import LandmarkSet

    hand = rigid_hand()
    rng = np.random.default_rng(1)
    clips = np.concatenate([translated(hand, np.zeros((30, 3))) + rng.normal(0, 1e-3, (1, 30, 21, 3)) for _ in range(2)])
    meta = pd.DataFrame({"video_id": ["a", "b"], "person_id": ["ase", "gss"], "gesture": ["A", "A"],
                         "split": ["train", "train"], "language": ["ase", "gss"]})
    data = LandmarkSet(clips, meta)
    stats, certified = real_statistics(data, interpolated={"gss"})
    assert certified and np.isfinite(stats["jitter"][0]) and np.isnan(stats["jitter"][1])
    assert np.isnan(stats["bone_cv"][1]) and np.isfinite(stats["finger_spread"][1])
    assert real_statistics(data, interpolated=None)[1] is False


def test_compare_distances():
    a = {n: np.arange(100.0) for n in STATISTICS}
    b = {n: np.arange(100.0) + 3.0 for n in STATISTICS}
    b["jitter"] = np.arange(100.0)
    d = compare(a, b)
    assert d["bone_cv"].wasserstein == pytest.approx(3.0) and d["bone_cv"].ks == pytest.approx(0.03)
    assert d["jitter"].wasserstein == 0.0 and d["jitter"].ks_pvalue == 1.0
    b["dropout_run"] = np.full(5, np.nan)
    assert np.isnan(compare(a, b)["dropout_run"].wasserstein)
    assert summary(a)["bone_cv"]["median"] == pytest.approx(49.5)
    assert NOISE_STATISTICS <= set(STATISTICS) and set(MATCHED) <= set(STATISTICS)


def _knobs(**kw) -> RealismKnobs:
    return dataclasses.replace(RealismKnobs.of(GeneratorConfig()), **kw)


def test_calibration_recovers_known_settings_from_synthetic_targets():
    """A 'real' target made by the generator at known settings (another seed), searched from a
    start without correlated noise or anatomy: the joint design finds both."""
    truth = _knobs(xy_noise_px=1.0, ar_noise_px=4.0, ar_coef=0.7, frame_dropout=0.0, landmark_dropout=0.0,
                   finger_bone_spread=0.15)
    target = synthetic_statistics(apply_knobs(GeneratorConfig(), truth), seed=SEARCH_SEED + 50, videos_per_gesture=30)
    start = dataclasses.replace(truth, ar_noise_px=0.0, ar_coef=0.0, finger_bone_spread=0.0)
    ranges = {"ar_noise_px": (0.0, 8.0), "ar_coef": (0.0, 0.95), "finger_bone_spread": (0.0, 0.3)}
    result = calibrate_realism(target, base=apply_knobs(GeneratorConfig(), start), ranges=ranges,
                               videos_per_gesture=5, candidates=20, rounds=2, seeds_per_candidate=2)
    # 20 clips per candidate cannot separate the AR scale from its coefficient finely (both raise
    # bone CV; the coefficient's share sets the autocorrelation): found, not pinned
    assert result.knobs.ar_noise_px >= 1.0 and result.knobs.ar_coef >= 0.3
    assert result.knobs.finger_bone_spread == pytest.approx(0.15, abs=0.08)
    assert result.check_objective < result.baseline_objective
    assert result.evaluations <= 1 + 2 * 20
    for name, why in result.not_closer.items():  # each with its distances and why
        assert why.startswith("distance ") and name in STATISTICS
        assert name not in UNMATCHABLE or UNMATCHABLE[name] in why
    lo, hi = result.consistent_ranges["ar_coef"]
    assert lo <= result.knobs.ar_coef <= hi


def test_calibration_refuses_reported_seeds_and_unknown_knobs():
    target = {n: np.ones(5) for n in STATISTICS}
    with pytest.raises(ConfigError, match="100000"):
        calibrate_realism(target, seed=3)
    with pytest.raises(ConfigError, match="unknown realism knob"):
        calibrate_realism(target, ranges={"depth_noise_coeff": (0.0, 1.0)})


def test_objective_is_zero_on_itself_and_grows_with_noise():
    cfg = GeneratorConfig()
    a = synthetic_statistics(cfg, seed=SEARCH_SEED, videos_per_gesture=6)
    assert objective(a, a) == 0.0
    b = synthetic_statistics(apply_knobs(cfg, _knobs(xy_noise_px=8.0)), seed=SEARCH_SEED, videos_per_gesture=6)
    assert objective(a, b) > 0.5


def test_preset_round_trips_through_apply_overrides():
    truth = _knobs(xy_noise_px=2.0, frame_dropout=0.001, landmark_dropout=0.0, rest_curl=0.3, ar_noise_px=1.0,
                   ar_coef=0.5, palm_bone_spread=0.05)
    target = synthetic_statistics(apply_knobs(GeneratorConfig(), truth), seed=SEARCH_SEED + 7, videos_per_gesture=6)
    result = calibrate_realism(target, ranges={"xy_noise_px": (2.0, 4.0), "ar_coef": (0.0, 0.9)},
                               videos_per_gesture=6, candidates=3, rounds=1, seeds_per_candidate=1)
    text = preset_text(result, provenance="test", real_note="synthetic stand-in")
    body = yaml.safe_load(text)
    assert body["defaults"] == ["synthetic", "_self_"]
    cfg = apply_overrides(GeneratorConfig(), body["synth"])
    assert RealismKnobs.of(cfg) == result.knobs
    with pytest.raises(ConfigError, match="synth.sensor.xy_noise"):
        apply_overrides(GeneratorConfig(), {"sensor": {"xy_noise": 1.0}})


def test_image_coordinates_are_the_perspective_projection():
    pts = np.array([[0.1, -0.05, 0.5], [0.1, -0.05, 1.0]])
    np.testing.assert_allclose(image_coordinates(pts, 600.0), [[120.0, -60.0], [60.0, -30.0]])
    # a hand pushed towards the camera grows in the image: its projected palm changes, the metric one not
    hand = rigid_hand()
    steps = np.zeros((40, 3))
    steps[:, 2] = np.linspace(0.0, -0.2, 40)
    clip = translated(hand, steps)
    assert sequence_statistics(clip)["bone_cv"][0] == pytest.approx(0.0, abs=1e-12)
    assert sequence_statistics(image_coordinates(clip, 615.0))["bone_cv"][0] > 0.05


def test_retime_is_what_pose_format_interpolate_does():
    pf = pytest.importorskip("pose_format.numpy.pose_body")
    rng = np.random.default_rng(3)
    t, fps, factor = 61, 25.0, 2.4
    seq = np.cumsum(rng.normal(0.0, 1.0, (t, 21, 2)), axis=0)
    seq[:4, 3] = np.nan  # missing at the start, in the middle and at the end
    seq[20:23, 7] = np.nan
    seq[-5:, 11] = np.nan
    conf = np.isfinite(seq).all(axis=-1).astype(np.float32)
    body = pf.NumPyPoseBody(fps, np.nan_to_num(seq)[:, None].astype(np.float32), conf[:, None])
    want = body.interpolate(round(fps / factor))
    got = retime(seq.astype(np.float32).astype(np.float64), fps=fps, factor=factor)
    data = np.asarray(want.data.filled(np.nan))[:, 0]
    missing = np.asarray(want.confidence)[:, 0] == 0
    assert got.shape == data.shape
    np.testing.assert_array_equal(np.isnan(got).all(axis=-1), missing)
    np.testing.assert_allclose(got[~missing], data[~missing], rtol=1e-4, atol=1e-3)
    assert np.isfinite(got[:, 7]).all()  # the interior gap is filled, as the lexicon's clips are
    assert retime(seq, fps=fps, factor=1.0) is not None and retime(seq, fps=fps, factor=1.0).shape == seq.shape


def test_anatomy_spread_is_the_cross_person_cv_of_bone_to_palm_ratios():
    hand = rigid_hand()
    base = translated(hand, np.zeros((10, 3)))[0]
    from repro.data.schema import BONES

    factors = np.array([0.9, 1.0, 1.1, 1.2])
    clips, groups, persons = [], [], []
    for p, f in enumerate(factors):
        clip = base.copy()
        # lengthen every finger bone (scale the finger chain about its MCP) and one palm bone by f
        for chain in ((5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20), (1, 2, 3, 4)):
            root = clip[:, chain[0]].copy()
            clip[:, chain[1:]] = root[:, None] + f * (clip[:, chain[1:]] - root[:, None])
        clips.append(clip)
        groups.append("A")
        persons.append(f"p{p}")
    s = anatomy_spread(np.stack(clips), groups=groups, persons=persons)
    assert s["finger_ratio_spread"][0] == pytest.approx(factors.std() / factors.mean(), rel=1e-6)
    assert s["palm_ratio_spread"][0] == pytest.approx(0.0, abs=1e-9)  # the palm bones did not change
    assert len(FINGER_BONES) == 15 and len(PALM_BONES) == 4 and all(BONES[k][0] == 0 for k in PALM_BONES)
    two = anatomy_spread(np.stack(clips[:2]), groups=groups[:2], persons=persons[:2])
    assert np.isnan(two["finger_ratio_spread"][0])  # fewer than 3 persons


def test_generator_knobs_move_the_statistics_that_see_them():
    base = GeneratorConfig()
    kw = dict(seed=SEARCH_SEED + 20, videos_per_gesture=10, time_factors=[2.0])
    plain = synthetic_statistics(base, **kw)
    ar = synthetic_statistics(apply_knobs(base, _knobs(ar_noise_px=4.0, ar_coef=0.8)), **kw)
    anatomy = synthetic_statistics(apply_knobs(base, _knobs(finger_bone_spread=0.2, palm_bone_spread=0.1)), **kw)
    assert np.nanmedian(ar["bone_autocorr"]) > np.nanmedian(plain["bone_autocorr"]) + 0.15
    assert np.nanmedian(anatomy["finger_ratio_spread"]) > 3 * np.nanmedian(plain["finger_ratio_spread"])
    assert np.nanmedian(anatomy["palm_ratio_spread"]) > 3 * np.nanmedian(plain["palm_ratio_spread"])
    # re-timing interpolates through the sensor's dropouts: only the clip ends stay missing
    native = synthetic_statistics(base, seed=SEARCH_SEED + 20, videos_per_gesture=10)
    assert np.nanmean(plain["dropout_rate"]) < 0.25 * np.nanmean(native["dropout_rate"])
    assert set(plain) == set(STATISTICS) and set(SEQUENCE_STATISTICS) < set(STATISTICS)


def test_knob_ranges_cover_the_knobs_and_the_defaults():
    names = {f.name for f in dataclasses.fields(RealismKnobs)}
    assert set(KNOB_RANGES) == names
    default = RealismKnobs.of(GeneratorConfig())
    for name, (lo, hi) in KNOB_RANGES.items():
        assert lo <= getattr(default, name) <= hi or name in ("frame_dropout", "landmark_dropout", "xy_noise_px")
    assert PersonDistribution().finger_bone_spread == 0.0 and SensorConfig().ar_noise_px == 0.0


# --------------------------------------------------------------------------- real data (slow)

REAL_DISTANCE = {"bone_cv": 0.05, "bone_autocorr": 0.16, "jitter": 0.2, "dropout_rate": 0.004}
"""How far the committed ``data=realistic`` preset may be from the real hands on fresh seeds, per
statistic (:func:`repro.realism.distance.distance_to_real`, image coordinates, the lexicon's
rate): W1 of the per-clip values for bone CV (under a third of the real 10-90 % spread, 0.17),
the bone-length autocorrelation (under half of it, 0.37) and jitter (under three quarters of it,
0.28: the gestures' own motion at the lexicon's rate keeps the upper tail apart,
docs/real_hands.md); for the missing rate the difference of the rates within clips that show the
hand (under 60 % of the real 0.0066)."""
FRESH_SEEDS = tuple(range(SEARCH_SEED + 20, SEARCH_SEED + 20 + SEEDS_PER_CANDIDATE))
"""Seeds neither the search, its check nor the report's evidence use."""


def _real_statistics(data):
    assert data.n_videos >= 500
    stats, certified = real_statistics(data)
    assert not certified  # the wheel does not say which languages were re-interpolated
    return stats


@pytest.fixture(scope="module")
def real_and_factors(real_hands):
    from repro.realism.evidence import lexicon_time_factors, real_lexicon_statistics

    real = _real_statistics(real_hands)
    for name in SEQUENCE_STATISTICS:
        assert np.isfinite(real[name]).sum() >= (40 if name == "dropout_run" else 500)
    factors = lexicon_time_factors(real_hands, real_lexicon_statistics()[1]["path"])
    assert len(factors) == real_hands.meta["language"].nunique() and min(factors.values()) >= 1.0
    return real, list(factors.values())


def _missing_rate_problem(preset, default, real):
    """Why the preset's missing rate is not near the real one, or None: within two standard errors
    of it (:func:`~repro.realism.statistics.missing_rate_se`, from the clips at hand: a few clips
    carry the whole rate) and nearer than the default's."""
    gap = abs(missing_rate(preset) - missing_rate(real))
    tolerance = 2.0 * np.hypot(missing_rate_se(preset), missing_rate_se(real))
    if not gap < tolerance:
        return f"missing rate {missing_rate(preset):.4g} is {gap:.4g} from the real one, over 2 SE ({tolerance:.4g})"
    d_preset = distance_to_real(preset, real, names=["dropout_rate"])["dropout_rate"]
    d_default = distance_to_real(default, real, names=["dropout_rate"])["dropout_rate"]
    if not d_preset < d_default:
        return f"missing-rate distance {d_preset:.4g} is not below the default's {d_default:.4g}"
    return None


def test_missing_rate_criterion_rejects_a_rate_off_by_its_errors():
    """The slow test's missing-rate criterion can fail: a preset without dropouts, and one within
    two errors of the real rate but farther than the default."""
    real = {"dropout_rate": np.r_[np.zeros(90), np.full(10, 0.05)]}  # rate 0.005, SE 0.0015
    near = {"dropout_rate": np.r_[np.zeros(1000), np.full(105, 0.05)]}  # rate 0.0048
    assert _missing_rate_problem(near, {"dropout_rate": np.zeros(100)}, real) is None
    assert "over 2 SE" in _missing_rate_problem({"dropout_rate": np.zeros(100)}, near, real)
    far = {"dropout_rate": np.r_[np.zeros(1000), np.full(140, 0.05)]}  # rate 0.0061, SE 0.0005
    assert "not below the default" in _missing_rate_problem(far, near, real)


@pytest.fixture(scope="module")
def preset_and_default(real_and_factors):
    """Statistics of conf/data/realistic.yaml and of the generator's defaults on FRESH_SEEDS pooled
    (160 clips each), in the real clips' coordinates and at their rate, with the real ones."""
    from pathlib import Path

    real, factors = real_and_factors
    body = yaml.safe_load((Path(__file__).parents[1] / "conf" / "data" / "realistic.yaml").read_text())
    assert not set(FRESH_SEEDS) & set(body["calibration_seeds"])
    kw = dict(seeds=FRESH_SEEDS, time_factors=factors)
    preset = pooled_statistics(apply_overrides(GeneratorConfig(), body["synth"]), **kw)
    default = pooled_statistics(GeneratorConfig(), **kw)
    return preset, default, real


@pytest.mark.slow
def test_committed_realistic_preset_is_near_the_real_hands_on_fresh_seeds(preset_and_default):
    """>= 500 real clips: bone CV, jitter, bone-length autocorrelation and missing rate each within
    REAL_DISTANCE of the real hands; bone CV, autocorrelation and missing rate nearer than the
    default's, the missing rate also within two standard errors of the real one
    (:func:`_missing_rate_problem`). Jitter nearer: below (open)."""
    preset, default, real = preset_and_default
    d_preset, d_default = distance_to_real(preset, real), distance_to_real(default, real)
    for name, bound in REAL_DISTANCE.items():
        assert d_preset[name] < bound, (name, d_preset[name])
    for name in ("bone_cv", "bone_autocorr"):
        assert d_preset[name] < d_default[name], (name, d_preset[name], d_default[name])
    problem = _missing_rate_problem(preset, default, real)
    assert problem is None, problem


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="open (issue 23): jitter's distance is the gestures' motion at the lexicon's "
                   "rate (its upper quarter carries 53-79 % of it); no noise level brings it clearly "
                   "below the default's, and matching bone CV needs more noise (docs/real_hands.md)")
def test_committed_realistic_preset_jitter_is_nearer_than_the_default(preset_and_default):
    preset, default, real = preset_and_default
    d_preset, d_default = distance_to_real(preset, real), distance_to_real(default, real)
    assert d_preset["jitter"] < d_default["jitter"], (d_preset["jitter"], d_default["jitter"])


def test_same_seed_gives_identical_statistics():
    cfg = GeneratorConfig()
    a = synthetic_statistics(cfg, seed=SEARCH_SEED + 3, videos_per_gesture=4)
    b = synthetic_statistics(cfg, seed=SEARCH_SEED + 3, videos_per_gesture=4)
    c = synthetic_statistics(cfg, seed=SEARCH_SEED + 4, videos_per_gesture=4)
    for name in STATISTICS:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.array_equal(a["jitter"], c["jitter"])


def test_realism_modules_stay_in_the_core():
    import subprocess
    import sys

    code = (
        "import sys, repro.realism.statistics, repro.realism.distance, repro.realism.calibration, repro.realism.preset,"
        " repro.data.pose, repro.data.lexicon\n"
        "heavy = [m for m in ('hydra', 'omegaconf', 'mlflow', 'matplotlib', 'cv2', 'pose_format')"
        " if m in sys.modules]\n"
        "print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
