"""The synthetic generator: determinism, physical plausibility, the paper's axes, splits."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from repro.data.schema import BONES
from repro.errors import ConfigError
from repro.synth import GeneratorConfig, SensorConfig, SplitPlan, generate, plan_videos
from repro.synth.hand import bone_lengths, forward_kinematics, rotation_matrices, to_frames
from repro.synth.persons import PersonDistribution

NOISELESS = dict(difficulty=0.0)


def _cfg(**kw) -> GeneratorConfig:
    base = dict(
        n_frames=150,
        splits=SplitPlan(train_persons=10, train_videos_per_gesture=20, test_persons=0,
                         test_videos_per_gesture=0, people_persons=0),
    )
    base.update(kw)
    return GeneratorConfig(**base)


@pytest.fixture(scope="module")
def clean():
    """200 noise-free videos of 10 persons."""
    return generate(_cfg(**NOISELESS), seed=11)


def test_same_seed_same_bytes_different_seed_different():
    cfg = _cfg(splits=SplitPlan(train_persons=2, train_videos_per_gesture=3, people_persons=2))
    assert generate(cfg, seed=5).sha256() == generate(cfg, seed=5).sha256()
    assert generate(cfg, seed=5).sha256() != generate(cfg, seed=6).sha256()


def test_output_does_not_depend_on_worker_count():
    cfg = _cfg(chunk_size=16, splits=SplitPlan(train_persons=3, train_videos_per_gesture=6, people_persons=4))
    assert generate(cfg, seed=2, workers=1).sha256() == generate(cfg, seed=2, workers=3).sha256()


def test_shapes_order_and_units(clean):
    assert clean.landmarks.shape == (80, 150, 21, 3)
    assert not np.isnan(clean.landmarks).any()  # difficulty 0: no dropouts
    z = clean.landmarks[..., 2]
    assert 0.2 < z.min() and z.max() < 1.0  # an arm's length from the camera, metres
    # MediaPipe order: fingertips (4, 8, 12, 16, 20) are farther from the wrist than their MCPs.
    dist = np.linalg.norm(clean.landmarks - clean.landmarks[:, :, :1], axis=-1).mean(axis=(0, 1))
    for mcp, tip in ((5, 8), (9, 12), (13, 16), (17, 20)):
        assert dist[tip] > dist[mcp]


def test_bone_lengths_constant_and_realistic(clean):
    b = np.array(BONES)
    lengths = np.linalg.norm(clean.landmarks[:, :, b[:, 1]] - clean.landmarks[:, :, b[:, 0]], axis=-1)
    spread = lengths.max(axis=1) - lengths.min(axis=1)  # per video and bone, over frames
    assert spread.max() < 1e-4  # quantisation (0.01 mm) is the only change
    knuckles = lengths[..., [4, 8, 12, 16]].mean(axis=(0, 1))  # wrist -> index..pinky MCP
    assert np.all((knuckles > 0.065) & (knuckles < 0.10))
    phalanges = np.delete(lengths, [0, 4, 8, 12, 16], axis=2)
    assert phalanges.min() > 0.013 and phalanges.max() < 0.052


def test_kinematics_preserves_bone_lengths_for_any_pose():
    rng = np.random.default_rng(0)
    n, t = 5, 7
    rotation = rotation_matrices(rng.normal(size=(n, 3, t)), axis=1)
    scale = rng.uniform(0.8, 1.2, n)
    pts = to_frames(forward_kinematics(rng.normal(size=(n, 3, t)), rotation, rng.random((n, 5, t)),
                                       scale=scale, handedness=np.where(rng.random(n) < 0.5, -1.0, 1.0)))
    b = np.array(BONES)
    lengths = np.linalg.norm(pts[:, :, b[:, 1]] - pts[:, :, b[:, 0]], axis=-1)
    np.testing.assert_allclose(lengths, np.broadcast_to(bone_lengths(scale)[:, None], lengths.shape), atol=1e-12)


def _wrist_variance(data, gesture):
    mask = (data.meta["gesture"] == gesture).to_numpy()
    return np.var(data.landmarks[mask][:, :, 0, :], axis=1)  # (videos, 3)


def test_dominant_axes_match_the_paper(clean):
    """Fig. 4: wave x-y, pick y, stack x-y-z, push z -- for (nearly) every person."""
    share = {g: (v / v.sum(axis=1, keepdims=True)) for g in ("wave", "pick", "stack", "push")
             for v in [_wrist_variance(clean, g)]}
    assert np.mean(share["push"][:, 2] > 0.6) >= 0.95
    assert np.mean(share["pick"][:, 1] > 0.6) >= 0.95
    assert np.mean(share["wave"][:, 0] + share["wave"][:, 1] > 0.8) >= 0.95
    assert np.mean(share["wave"][:, 2] < 0.15) >= 0.95
    assert np.mean(share["stack"].min(axis=1) > 0.05) >= 0.95  # all three axes move
    assert share["stack"].min(axis=1).mean() > 0.15
    for g in ("push", "pick", "wave"):  # ... which the single-axis gestures do not
        assert share[g].min(axis=1).mean() < 0.06


def test_trajectories_are_smooth_and_start_and_end_at_rest(clean):
    wrist = clean.landmarks[:, :, 0, :]
    speed = np.linalg.norm(np.diff(wrist, axis=1), axis=-1) * 30.0  # m/s
    assert speed.max() < 2.5  # no teleporting: a hand moves < 2.5 m/s
    # First and last 0.2 s: only tremor and sway (a few cm/s at most), no gesture motion.
    assert np.percentile(speed[:, :6], 99) < 0.08
    assert np.percentile(speed[:, -6:], 99) < 0.08
    assert np.percentile(speed.max(axis=1), 5) > 0.2  # and in between the hand really moves


def test_pick_closes_the_fingers(clean):
    mask = (clean.meta["gesture"] == "pick").to_numpy()
    tips_to_wrist = np.linalg.norm(clean.landmarks[mask][:, :, 12] - clean.landmarks[mask][:, :, 0], axis=-1)
    assert np.all(tips_to_wrist[:, 0] - tips_to_wrist.min(axis=1) > 0.02)  # the fist is > 2 cm shorter


def test_persons_differ_and_repetitions_vary():
    data = generate(_cfg(**NOISELESS), seed=4)
    m = data.meta
    scale = np.linalg.norm(data.landmarks[:, 0, 12] - data.landmarks[:, 0, 0], axis=-1)  # hand length
    per_person = [scale[(m["person_id"] == p).to_numpy()] for p in m["person_id"].unique()]
    within = np.mean([s.std() for s in per_person])
    between = np.std([s.mean() for s in per_person])
    assert between > 2 * within  # hand size is a person's trait
    wave = (m["gesture"] == "wave").to_numpy() & (m["person_id"] == m["person_id"][0]).to_numpy()
    reps = data.landmarks[wave][:, :, 0, 0]
    assert not np.allclose(reps[0], reps[1])  # two repetitions of one person are not identical


def _bone_table(data):
    b = np.array(BONES)
    return np.linalg.norm(data.landmarks[:, :, b[:, 1]] - data.landmarks[:, :, b[:, 0]], axis=-1)  # (n, t, 20)


def test_anatomy_draws_bone_proportions_per_person_and_keeps_bones_rigid():
    spread = dict(finger_bone_spread=0.15, palm_bone_spread=0.06)
    cfg = _cfg(**NOISELESS, persons=PersonDistribution(**spread))
    data = generate(cfg, seed=3)
    lengths = _bone_table(data)
    assert (lengths.max(axis=1) - lengths.min(axis=1)).max() < 1e-4  # rigid in every frame
    ratio = lengths[:, 0] / lengths[:, 0, [8]]  # per video, bone / wrist-to-middle-MCP (the palm)
    person = data.meta["person_id"].to_numpy()
    first = {p: np.flatnonzero(person == p) for p in np.unique(person)}
    for rows in first.values():  # one person's repetitions share the anatomy
        np.testing.assert_allclose(ratio[rows], ratio[rows[:1]].repeat(len(rows), 0), rtol=1e-3)
    per_person = np.log(np.stack([ratio[rows[0]] for rows in first.values()]))  # (10, 20)
    finger = [k for k in range(20) if k % 4]  # the three phalanges of each finger
    palm = [0, 4, 12, 16]  # wrist -> thumb CMC, index, ring, pinky MCP (the middle one is the unit)
    # a log-ratio of two bones with independent log-s.d. s has s.d. s * sqrt(2); 10 persons: loose
    assert 0.6 * spread["finger_bone_spread"] < per_person[:, finger].std(axis=0).mean() / np.sqrt(2) < 1.5 * 0.15
    assert 0.5 * spread["palm_bone_spread"] < per_person[:, palm].std(axis=0).mean() / np.sqrt(2) < 1.6 * 0.06
    ref = np.log(ratio)[:1]
    plain = _bone_table(generate(_cfg(**NOISELESS), seed=3))[:, 0]
    assert np.log(plain / plain[:, [8]]).std(axis=0).max() < 1e-3  # without anatomy: one set of proportions
    assert np.abs(np.log(ratio) - ref).max() > 0.1


def test_anatomy_and_correlated_noise_off_leave_the_streams_alone():
    """Spreads of 0 and no correlated noise draw nothing: the bytes of the defaults."""
    cfg = _cfg(splits=SplitPlan(train_persons=2, train_videos_per_gesture=2, people_persons=1))
    explicit = dataclasses.replace(cfg, persons=PersonDistribution(finger_bone_spread=0.0, palm_bone_spread=0.0),
                                   sensor=SensorConfig(ar_noise_px=0.0, ar_coef=0.9, edge_dropout=0.0))
    assert generate(cfg, seed=1).sha256() == generate(explicit, seed=1).sha256()
    on = dataclasses.replace(cfg, sensor=SensorConfig(ar_noise_px=1.0))
    assert generate(cfg, seed=1).sha256() != generate(on, seed=1).sha256()


def test_correlated_noise_has_its_coefficient_and_scale():
    base = dict(xy_noise_px=0.0, detector_jitter_m=0.0, depth_noise_coeff=0.0, frame_dropout=0.0,
                landmark_dropout=0.0, quantum_m=0.0)
    clean = generate(_cfg(sensor=SensorConfig(**base), difficulty=0.0), seed=8).landmarks
    noisy = generate(_cfg(sensor=SensorConfig(**base, ar_noise_px=2.0, ar_coef=0.8)), seed=8).landmarks
    err = noisy - clean
    assert np.all(err[..., 2] == 0.0)  # image plane only
    px = err[..., :2] / clean[..., 2:3] * 615.0  # back to pixels
    assert px.std() == pytest.approx(2.0, rel=0.05)
    lag1 = np.mean(px[:, 1:] * px[:, :-1]) / np.mean(px**2)
    assert lag1 == pytest.approx(0.8, abs=0.03)


def test_edge_dropouts_are_runs_at_the_clip_ends():
    sensor = SensorConfig(frame_dropout=0.0, landmark_dropout=0.0, edge_dropout=0.5, edge_dropout_frames=3)
    data = generate(_cfg(sensor=sensor), seed=9).landmarks
    missing = np.isnan(data).all(axis=(2, 3))  # (videos, frames): whole frames only
    assert np.isnan(data).any(axis=(2, 3)).sum() == missing.sum()
    assert not missing[:, 3:-3].any()  # never inside the clip
    lead = missing[:, :3]
    assert np.all(lead[:, 1:] <= lead[:, :-1])  # a run from the first frame on
    starts = lead[:, 0].mean()
    assert 0.35 < starts < 0.65 and 0.35 < missing[:, -1].mean() < 0.65
    assert 1.5 < lead.sum(axis=1)[lead[:, 0]].mean() < 2.5  # lengths uniform on 1..3


def test_left_handed_persons_mirror_the_thumb():
    cfg = _cfg(**NOISELESS)
    right = dataclasses.replace(cfg, persons=dataclasses.replace(cfg.persons, left_handed_prob=0.0))
    left = dataclasses.replace(cfg, persons=dataclasses.replace(cfg.persons, left_handed_prob=1.0))
    r, l = generate(right, seed=1), generate(left, seed=1)
    wave = (r.meta["gesture"] == "wave").to_numpy()
    # Palm to the camera: a right thumb tip is at +x of the wrist, a left one at -x.
    assert np.all(r.landmarks[wave][:, 0, 4, 0] > r.landmarks[wave][:, 0, 0, 0])
    assert np.all(l.landmarks[wave][:, 0, 4, 0] < l.landmarks[wave][:, 0, 0, 0])


def test_splits_follow_the_paper_and_are_person_disjoint():
    plan = plan_videos(GeneratorConfig())
    counts = plan.groupby(["split", "gesture"]).size()
    assert (counts["train"] == 20).all() and (counts["test"] == 2).all()
    assert counts["people"].sum() == 50 and set(counts["people"]) <= {12, 13}  # 50 people, one test each
    persons = plan.groupby("split")["person_id"].unique()
    assert len(persons["people"]) == 50
    assert set(persons["train"]).isdisjoint(persons["test"])
    assert set(persons["train"]).isdisjoint(persons["people"])
    assert set(persons["test"]).isdisjoint(persons["people"])


def test_one_gesture_per_person_cycles_through_vocabulary():
    plan = plan_videos(GeneratorConfig(splits=SplitPlan(people_persons=50, people_gestures_per_person=1)))
    people = plan[plan["split"] == "people"]
    assert len(people) == 50 and people["person_id"].nunique() == 50
    assert set(people.groupby("gesture").size()) <= {12, 13}


def test_sensor_noise_grows_with_difficulty_and_depth():
    cfg = _cfg(splits=SplitPlan(train_persons=4, train_videos_per_gesture=8, people_persons=0))
    truth = generate(dataclasses.replace(cfg, difficulty=0.0), seed=9).landmarks
    noisy1 = generate(dataclasses.replace(cfg, difficulty=1.0), seed=9).landmarks
    noisy3 = generate(dataclasses.replace(cfg, difficulty=3.0), seed=9).landmarks
    err1, err3 = np.nanstd(noisy1 - truth, axis=(0, 1, 2)), np.nanstd(noisy3 - truth, axis=(0, 1, 2))
    assert np.all(err3 > 2.5 * err1)
    assert err1[2] > err1[0]  # depth noisier than x at arm's length
    missing1, missing3 = np.isnan(noisy1).mean(), np.isnan(noisy3).mean()
    assert 0.005 < missing1 < 0.04 and missing3 > 2 * missing1


def test_dropouts_are_whole_frames_or_whole_landmarks():
    cfg = _cfg(sensor=SensorConfig(frame_dropout=0.2, landmark_dropout=0.0),
               splits=SplitPlan(train_persons=1, train_videos_per_gesture=2, people_persons=0))
    x = generate(cfg, seed=0).landmarks
    frame_missing = np.isnan(x).all(axis=(2, 3))
    assert 0.1 < frame_missing.mean() < 0.3
    assert np.array_equal(np.isnan(x).any(axis=(2, 3)), frame_missing)


def test_outliers_jump_in_depth():
    base = _cfg(splits=SplitPlan(train_persons=1, train_videos_per_gesture=2, people_persons=0), difficulty=0.0)
    with_out = dataclasses.replace(base, difficulty=1.0, sensor=SensorConfig(
        xy_noise_px=0, depth_noise_coeff=0, detector_jitter_m=0, frame_dropout=0, landmark_dropout=0,
        outlier_prob=0.05, outlier_scale_m=0.05))
    diff = generate(with_out, seed=3).landmarks - generate(base, seed=3).landmarks
    moved = np.abs(diff) > 1e-9
    assert moved[..., 2].any() and not moved[..., :2].any()


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(n_frames=1), "n_frames"),
        (dict(fps=0.0), "fps"),
        (dict(difficulty=-1.0), "difficulty"),
        (dict(splits=SplitPlan(train_persons=0)), "train_persons"),
        (dict(sensor=SensorConfig(frame_dropout=1.5)), "frame_dropout"),
        (dict(sensor=SensorConfig(ar_coef=1.0)), "ar_coef"),
        (dict(sensor=SensorConfig(ar_noise_px=-1.0)), "ar_noise_px"),
        (dict(sensor=SensorConfig(edge_dropout=2.0)), "edge_dropout"),
        (dict(persons=PersonDistribution(finger_bone_spread=-0.1)), "finger_bone_spread"),
    ],
)
def test_invalid_config_names_the_field(kw, field):
    with pytest.raises(ConfigError, match=field):
        generate(_cfg(**kw), seed=0)


def test_unknown_gesture_for_generator():
    with pytest.raises(ConfigError, match="no motion program for gesture"):
        generate(_cfg(), seed=0, gestures=["wave", "salute"])


def test_streamed_features_equal_features_of_the_full_dataset():
    from repro.features import landmark_features
    from repro.synth import generate_features

    cfg = _cfg(chunk_size=32, splits=SplitPlan(train_persons=2, train_videos_per_gesture=4, people_persons=10))
    seen = []
    streamed, meta = generate_features(cfg, landmark_features, seed=8, progress=seen.append)
    full = generate(cfg, seed=8)
    assert np.array_equal(streamed, landmark_features(full.landmarks))  # bit-identical
    assert meta.equals(full.meta)
    assert sum(seen) == full.n_videos and len(seen) == -(-full.n_videos // 32)


def test_committed_reference_manifest_is_what_the_code_generates():
    import json
    from pathlib import Path

    manifest = json.loads((Path(__file__).parents[1] / "data/synthetic/default/manifest.json").read_text())
    assert manifest["seed"] == 0 and manifest["generator"] == _plain(GeneratorConfig())
    assert generate(GeneratorConfig(), seed=0).sha256() == manifest["dataset_sha256"]


def _plain(cfg):
    from repro.config import as_plain

    return as_plain(cfg)


# --------------------------------------------------------------------------- compiled feature path


@pytest.mark.parametrize(
    "kw",
    [
        {},  # the defaults: noise, dropouts, 0.01 mm quantisation
        dict(sensor=SensorConfig(frame_dropout=0.2, landmark_dropout=0.1)),
        dict(difficulty=0.0, sensor=SensorConfig(quantum_m=0.0)),  # unquantised, noise-free
        dict(n_frames=40, fps=8.0, chunk_size=7),
        # anatomy per person and correlated tracker noise
        dict(persons=PersonDistribution(finger_bone_spread=0.15, palm_bone_spread=0.07),
             sensor=SensorConfig(ar_noise_px=3.0, ar_coef=0.7)),
        dict(difficulty=0.5, persons=PersonDistribution(palm_bone_spread=0.1),
             sensor=SensorConfig(ar_noise_px=2.0, edge_dropout=0.5, edge_dropout_frames=4)),
    ],
)
def test_compiled_variance_features_equal_the_numpy_path(kw):
    from repro.features import landmark_features
    from repro.synth.generate import generate_variance_features

    cfg = _cfg(**{"splits": SplitPlan(train_persons=2, train_videos_per_gesture=3, people_persons=5), **kw})
    fast, meta = generate_variance_features(cfg, seed=4)
    full = generate(cfg, seed=4)
    slow = landmark_features(full.landmarks)
    assert meta.equals(full.meta)
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-18)  # summation order aside
    again, _ = generate_variance_features(cfg, seed=4)
    assert np.array_equal(again, fast)  # deterministic


def test_compiled_path_with_outliers_falls_back_to_numpy_exactly():
    from repro.features import landmark_features
    from repro.synth.generate import generate_variance_features

    cfg = _cfg(sensor=SensorConfig(outlier_prob=0.05), splits=SplitPlan(train_persons=1, train_videos_per_gesture=2,
                                                                       people_persons=0))
    fast, _ = generate_variance_features(cfg, seed=2)
    assert np.array_equal(fast, landmark_features(generate(cfg, seed=2).landmarks))


def test_compiled_path_rejects_landmarks_seen_too_rarely():
    from repro.errors import DataError
    from repro.synth.generate import generate_variance_features

    cfg = _cfg(sensor=SensorConfig(landmark_dropout=0.97), splits=SplitPlan(train_persons=1, train_videos_per_gesture=1,
                                                                           people_persons=0))
    with pytest.raises(DataError, match="valid frame"):
        generate_variance_features(cfg, seed=0, min_valid_frames=10)
