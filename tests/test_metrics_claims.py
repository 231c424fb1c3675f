"""Metrics with known values and the claim rules."""
from __future__ import annotations

import numpy as np
import pytest

from repro.claims import claims_markdown, evaluate_claims
from repro.evaluation.metrics import accuracy_with_interval, cluster_agreement, silhouette
from repro.evaluation.stats import proportion_interval


def test_wilson_interval_of_the_papers_48_of_50():
    low, high = proportion_interval(48, 50)
    # closed form: (p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), z = 1.959964
    z, n, p = 1.959963984540054, 50, 0.96
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert low == pytest.approx(centre - half, abs=1e-9) and high == pytest.approx(centre + half, abs=1e-9)
    assert 0.86 < low < 0.87 and 0.98 < high < 0.99


def test_accuracy_with_interval():
    acc = accuracy_with_interval(["a", "b", "a", "a"], ["a", "b", "b", "a"])
    assert acc["accuracy"] == 0.75 and acc["correct"] == 3 and acc["n"] == 4
    assert acc["ci_low"] < 0.75 < acc["ci_high"]


def test_silhouette_known_and_undefined():
    pts = np.array([[0.0], [0.0], [10.0], [10.0]])
    score, reason = silhouette(pts, np.array([0, 0, 1, 1]))
    assert score == pytest.approx(1.0) and reason is None
    score, reason = silhouette(pts, np.zeros(4, dtype=int))
    assert score is None and "one cluster" in reason


def test_cluster_agreement_is_label_permutation_invariant():
    agree = cluster_agreement(["a", "a", "b", "b"], [1, 1, 0, 0])
    assert agree["ari"] == pytest.approx(1.0) and agree["nmi"] == pytest.approx(1.0)


SPECS = [
    {"id": "w", "metric": "s", "rule": "within", "paper_value": 0.62, "tolerance": 0.05},
    {"id": "m", "metric": "t", "rule": "at_most", "paper_value": 0.33, "evidence": "not_comparable"},
    {"id": "l", "metric": "t", "rule": "at_least", "paper_value": 0.33, "evidence": "not_comparable"},
    {"id": "e", "metric": "n", "rule": "equals", "paper_value": 80, "evidence": "by_construction"},
    {"id": "g", "metric": "s", "rule": "greater", "compare_to": "b"},
    {"id": "i", "metric": "acc", "rule": "proportion", "paper_value": 0.96, "paper_interval": [0.86, 0.99],
     "paper_successes": 48, "paper_trials": 50, "successes_metric": "k", "trials_metric": "nv"},
    {"id": "x", "metric": "absent", "rule": "within", "paper_value": 1, "tolerance": 1, "note": "needs video"},
]


def _verdicts(metrics, **kw):
    return {v["id"]: v for v in evaluate_claims(SPECS, metrics, **kw)}


def test_single_run_checks_non_evidence_claims_and_leaves_measured_ones_inconclusive():
    good = _verdicts({"s": 0.6, "t": 0.1, "n": 80, "b": 0.5, "acc": 0.96, "k": 192, "nv": 200})
    assert {k: v["check"] for k, v in good.items() if k in "mle"} == {"m": "holds", "l": "fails", "e": "holds"}
    assert {k: v["verdict"] for k, v in good.items()} == {
        "w": "inconclusive", "m": "not applicable", "l": "not applicable", "e": "not applicable",
        "g": "inconclusive", "i": "inconclusive", "x": "not applicable",
    }
    assert "needs video" in good["x"]["reason"] and good["x"]["check"] == "not measured"
    bad = _verdicts({"s": 0.5, "t": 0.5, "n": 79, "b": 0.55, "acc": 0.5, "k": 100, "nv": 200})
    assert [bad[k]["check"] for k in "wmel"] == ["fails", "fails", "fails", "holds"]
    assert bad["g"]["check"] == "inconclusive"  # one paired difference: no test, so no direction


def test_single_run_with_min_replicates_one_decides():
    good = _verdicts({"s": 0.6, "b": 0.5, "k": 192, "nv": 200}, min_replicates=1)
    assert [good[k]["verdict"] for k in "wi"] == ["inconclusive", "consistent"]  # no CI from one value
    assert good["i"]["details"]["count_check"]["fit"]["method"].startswith("pooled binomial")  # one replicate
    assert good["g"]["verdict"] == "inconclusive"  # one difference has no interval either


def test_single_run_keeps_the_keys_the_report_reads():
    (v,) = evaluate_claims([SPECS[0]], {"s": 0.6})
    for key in ("id", "statement", "source", "metric", "rule", "paper_value", "paper_interval", "tolerance",
                "reproduced", "reproduced_interval", "verdict", "reason", "status", "class"):
        assert key in v, key
    assert v["reproduced"] == 0.6 and v["reproduced_interval"] is None


def test_undefined_metric_reason_and_calibrated_status():
    v = _verdicts({"s": None}, undefined={"s": "train: undefined: all points fall into one cluster"},
                  calibrated={"w"})
    assert v["w"]["verdict"] == "not applicable" and "one cluster" in v["w"]["reason"]
    assert v["w"]["status"] == "calibrated" and v["m"]["status"] == "out-of-sample"
    assert v["w"]["class"] == "calibrated" and v["m"]["class"] == "not comparable"


def test_claims_markdown_lists_every_claim():
    text = claims_markdown(evaluate_claims(SPECS, {"s": 0.6}))
    for spec in SPECS:
        assert f"`{spec['id']}`" in text


def test_claim_note_travels_with_every_verdict():
    spec = {"id": "t", "metric": "t", "rule": "at_most", "paper_value": 0.33, "note": "other hardware",
            "evidence": "not_comparable"}
    (v,) = evaluate_claims([spec], {"t": 0.01})
    assert v["check"] == "holds" and "other hardware" in v["reason"] and "not comparable" in v["reason"]
