"""Claim verdicts over replicates: each rule on constructed inputs whose answer is known."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from repro import stats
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
from repro.variance_axes import axis_share_metrics, axis_shares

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


# --------------------------------------------------------------------------- greater


def test_greater_difference_centred_on_zero_is_no_detectable_difference():
    a = [0.60, 0.62, 0.58, 0.61, 0.59, 0.60]
    d = [0.01, -0.01, 0.02, -0.02, 0.005, -0.005]
    v = _one(GREATER, _reps(a=a, b=[x - y for x, y in zip(a, d)]))
    assert v["mean"] == pytest.approx(0.0, abs=1e-12)
    assert v["verdict"] == "no detectable difference"
    pd = v["details"]["paired_difference"]
    assert pd["p_value"] is not None and pd["p_value"] > 0.5 and "Wilcoxon p" in v["reason"]
    assert "d_z" in v["reason"] and v["values"] == pytest.approx(d)


def test_greater_above_and_below_zero():
    a = [0.60, 0.61, 0.62, 0.63, 0.64]
    up = _one(GREATER, _reps(a=a, b=[x - 0.05 + 0.001 * i for i, x in enumerate(a)]))
    assert up["ci"][0] > 0 and up["verdict"] == "reproduced"
    down = _one(GREATER, _reps(a=a, b=[x + 0.05 + 0.001 * i for i, x in enumerate(a)]))
    assert down["ci"][1] < 0 and down["verdict"] == "contradicted"


def test_greater_uses_the_statistics_module():
    a, b = [0.6, 0.7, 0.65, 0.62, 0.66], [0.61, 0.64, 0.66, 0.6, 0.6]
    v = _one(GREATER, _reps(a=a, b=b))
    assert v["details"]["paired_difference"] == stats.paired_difference(a, b).to_dict()


# --------------------------------------------------------------------------- proportion


def test_48_of_50_against_200_of_200_many_seeds_is_significantly_better():
    # 5 seeds of 200/200: pooled 1000/1000; Fisher separates it from 48/50, 48 lies outside
    v = _one(ACCURACY, _reps(k=[200] * 5, n=[200] * 5))
    d = v["details"]
    assert (d["pooled_successes"], d["pooled_trials"]) == (1000, 1000)
    assert d["fisher_p"] == pytest.approx(stats.fisher_two_proportions(48, 50, 1000, 1000))
    assert d["fisher_p"] < 0.05 and not d["predictive_interval"][0] <= 48 <= d["predictive_interval"][1]
    assert v["verdict"] == "not reproduced" and "significantly better" in v["reason"]
    assert d["reproduction_better"] is True


def test_48_of_50_against_a_single_200_of_200_run():
    # issue 10: Fisher's exact test separates 200/200 from 48/50 (p = 0.039)
    assert stats.fisher_two_proportions(48, 50, 200, 200) == pytest.approx(0.039, abs=5e-4)
    v = _one({**ACCURACY, "min_replicates": 1}, _reps(k=[200], n=[200]))
    lo, hi = v["details"]["predictive_interval"]
    assert v["details"]["fisher_p"] < 0.05
    expected = "not reproduced" if not lo <= 48 <= hi else "inconclusive"
    assert v["verdict"] == expected


def test_a_reproduction_near_the_papers_rate_is_reproduced():
    v = _one(ACCURACY, _reps(k=[190, 193, 191, 192, 194], n=[200] * 5))
    lo, hi = v["details"]["predictive_interval"]
    assert lo <= 48 <= hi and v["details"]["fisher_p"] >= 0.05
    assert v["verdict"] == "reproduced" and "consistent" in v["reason"]
    worse = _one(ACCURACY, _reps(k=[150] * 5, n=[200] * 5))
    assert worse["verdict"] == "not reproduced" and "significantly worse" in worse["reason"]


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
    calibrated = ["table3_silhouette_proposed", "table3_silhouette_baseline"]
    for source in ("synthetic", "landmarks", None):
        verdicts = judge_claims(specs, reps, calibrated=calibrated, data_source=source)
        for v in verdicts:
            if v["class"] != "measured":
                assert v["verdict"] == "not applicable", (source, v["id"])
        counted = {v["id"] for v in verdicts if v["class"] == "measured" and v["verdict"] == "reproduced"}
        assert not counted & set(calibrated)
        assert not counted & {"train_videos", "train_points", "test_videos", "frames_per_video", "realtime_persons"}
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


def test_em_convergence_over_replicates():
    spec = next(c for c in CLAIMS["claims"] if c["id"] == "em_converges")
    assert _one(spec, _reps(em_converged=[1] * 6))["verdict"] == "reproduced"
    v = _one(spec, _reps(em_converged=[1, 1, 0, 1, 1, 1]))
    assert v["verdict"] == "not reproduced" and "5/6" in v["reason"]


def test_robot_tasks_pool_the_episodes():
    """The committed robot claim: episodes are its trials, pooled; one run's 8 episodes cannot
    decide >= 95 %, 80 successful ones can, a run where half fail is not reproduced."""
    spec = next(c for c in CLAIMS["claims"] if c["id"] == "robot_executes_tasks")
    one = lambda k, n: _one(spec, [{"task_success_rate": k / n, "task_success_count": k, "task_success_videos": n}])
    assert one(8, 8)["verdict"] == "inconclusive"
    assert one(80, 80)["verdict"] == "reproduced"
    assert one(4, 8)["verdict"] == "not reproduced"
    assert "arm simulated" in spec["note"]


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
    assert RULE_DOCS["within"] in text and "## Interpretations" in text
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
