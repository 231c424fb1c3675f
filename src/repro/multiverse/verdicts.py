"""Every claim judged over the accepted worlds: pooled, per world, robust or world-dependent
(:mod:`repro.multiverse`); the body of ``multiverse.json``."""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from repro.claims import EVIDENCE, judge_claims
from repro.claims.estimands import ALPHA
from repro.errors import ConfigError
from repro.multiverse.conditioning import CONDITIONING, claim_class, condition, conditioning_targets, plain

__all__ = ["ROBUST_SHARE", "TREE_DEPTH", "DEPENDS", "RULE_TEXT", "effect", "robustness", "judge_multiverse"]

ROBUST_SHARE = 0.9
"""A verdict is robust when at least this share of the accepted worlds gives it."""
TREE_DEPTH = 2
"""Depth of the decision tree that names the deciding knob of a world-dependent verdict."""
DEPENDS = "depends on the world"

RULE_TEXT = (
    "Worlds: a seeded {design} design over the knobs' ranges. Conditioning: rejection ABC -- a world is "
    "accepted when the paper's Table III values lie inside the 95 % prediction region of one paper-sized "
    "experiment in that world (Hotelling's region from the world's replicates: F test on "
    "n(n-k)/(k(n-1)(n+1)) * Mahalanobis d2, accepted iff p > {alpha:g}); the tolerance is the world's own "
    "predictive spread, not tuned. Claims: the rules of repro.claims on the replicates of all accepted worlds "
    "pooled (one paper-sized experiment in a world drawn from them); per claim the share of accepted worlds "
    "(each judged alone) giving each verdict: robust when >= {robust:.0%} agree, else it depends on the world "
    "and the knob of largest importance in a depth-{depth} decision tree (scikit-learn, random_state=0) of "
    "the per-world verdict on the knobs decides it."
)


# --------------------------------------------------------------------------- per claim


def effect(values: Sequence[float | None]) -> dict[str, Any]:
    """Mean of a claim's judged quantity in one world and the central 95 % of its replicates
    (one paper-sized experiment's range)."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not v.size:
        return {"mean": None, "low": None, "high": None, "n": 0}
    lo, hi = np.quantile(v, [ALPHA / 2, 1 - ALPHA / 2])
    return {"mean": float(v.mean()), "low": float(lo), "high": float(hi), "n": int(v.size)}


def robustness(verdicts: Sequence[str], knob_values: np.ndarray | Sequence[Sequence[float]],
               knob_names: Sequence[str]) -> dict[str, Any]:
    """Shares of each verdict over worlds, robust or not, and the deciding knob when not.

    Returns ``shares`` (verdict -> share, most frequent first, ties by name), ``majority``,
    ``robust`` (majority share >= :data:`ROBUST_SHARE`), ``verdict`` (the majority when robust,
    else :data:`DEPENDS`), and when it depends: ``deciding_knob``, ``importances``, ``split``
    (the tree's first split: knob, threshold, the majority verdict on each side) and
    ``tree_accuracy`` (share of worlds the tree classifies right).
    """
    labels = [str(v) for v in verdicts]
    n = len(labels)
    if n == 0:
        return {"n_worlds": 0, "shares": {}, "majority": None, "robust": False, "verdict": "inconclusive",
                "reason": "no accepted world"}
    counts: dict[str, int] = {}
    for v in labels:
        counts[v] = counts.get(v, 0) + 1
    order = sorted(counts, key=lambda v: (-counts[v], v))
    shares = {v: counts[v] / n for v in order}
    majority = order[0]
    out: dict[str, Any] = {"n_worlds": n, "shares": shares, "majority": majority,
                           "robust": shares[majority] >= ROBUST_SHARE}
    if out["robust"]:
        out["verdict"] = majority
        return out
    out["verdict"] = DEPENDS
    x = np.asarray(knob_values, dtype=float).reshape(n, len(knob_names))
    from sklearn.tree import DecisionTreeClassifier  # scikit-learn: a core dependency, loaded when needed

    tree = DecisionTreeClassifier(max_depth=TREE_DEPTH, random_state=0).fit(x, labels)
    imp = tree.feature_importances_
    best = int(np.argmax(imp))  # first maximum: ties by knob order
    out["importances"] = {name: float(v) for name, v in zip(knob_names, imp)}
    out["deciding_knob"] = knob_names[best] if imp[best] > 0 else None
    out["tree_accuracy"] = float(tree.score(x, labels))
    t = tree.tree_
    if t.node_count > 1:
        f, thr = int(t.feature[0]), float(t.threshold[0])
        side = x[:, f] <= thr
        out["split"] = {"knob": knob_names[f], "threshold": thr,
                        "below": _majority([l for l, s in zip(labels, side) if s]),
                        "above": _majority([l for l, s in zip(labels, side) if not s]),
                        "n_below": int(side.sum()), "n_above": int((~side).sum())}
    return out


def _majority(labels: Sequence[str]) -> str | None:
    if not labels:
        return None
    counts: dict[str, int] = {}
    for v in labels:
        counts[v] = counts.get(v, 0) + 1
    return sorted(counts, key=lambda v: (-counts[v], v))[0]


# --------------------------------------------------------------------------- the whole multiverse


def judge_multiverse(specs: Sequence[Mapping[str, Any]], worlds: Sequence[Mapping[str, Any]],
                     knob_names: Sequence[str], *, min_replicates: int = 5,
                     data_source: str = "synthetic") -> dict[str, Any]:
    """Condition the worlds, judge every claim pooled and per world: ``multiverse.json``'s body.

    Parameters
    ----------
    specs : claim specifications (``conf/paper/claims.yaml``'s ``claims``).
    worlds : per world ``index``, ``knobs`` (name -> value), ``status`` (``run``: ``replicates``
        holds one metrics dict per seed; anything else -- ``screened out``, ``failed``,
        ``not run`` -- is listed and not used) and optional ``screen`` / ``error`` details.
    knob_names : the knobs in the design's order (deciding-knob ties go to the earlier one).
    data_source : the worlds' ``data.source`` (claims whose class depends on it, the axis claims).
    """
    specs = [{k: plain(v) for k, v in dict(s).items()} for s in specs]
    targets = conditioning_targets(specs, data_source)
    if not targets:
        raise ConfigError("no claim of evidence class 'conditioning' with rule 'predictive' in the claims: "
                          "nothing to condition the worlds on")
    metrics = list(targets)
    measured = {s["id"] for s in specs if claim_class(s, data_source) == EVIDENCE}
    out_worlds, accepted = [], []
    for w in worlds:
        rec = {"index": int(w["index"]), "knobs": dict(w["knobs"]), "status": w.get("status", "run")}
        for key in ("screen", "error", "run_dir"):
            if w.get(key) is not None:
                rec[key] = w[key]
        reps = list(w.get("replicates") or [])
        if rec["status"] == "run":
            values = [[_num(r.get(m)) for m in metrics] for r in reps]
            c = condition(np.array(values, dtype=float).reshape(len(values), len(metrics)),
                          [targets[m] for m in metrics])
            rec["conditioning"] = c.to_dict()
            rec["n_replicates"] = len(reps)
            rec["accepted"] = c.accepted
            judged = [r for r in judge_claims(specs, reps, min_replicates=min_replicates, data_source=data_source) if r["id"] in measured]
            rec["verdicts"] = {r["id"]: r["verdict"] for r in judged}
            rec["effects"] = {r["id"]: effect(r["values"]) for r in judged}
            if c.accepted:
                accepted.append((rec, reps))
        else:
            rec["accepted"] = False
        out_worlds.append(rec)
    pooled_reps = [r for _, reps in accepted for r in reps]
    pooled = judge_claims(specs, pooled_reps, min_replicates=min_replicates, data_source=data_source) if pooled_reps else []
    pooled_by_id = {r["id"]: r for r in pooled}
    x = np.array([[rec["knobs"][k] for k in knob_names] for rec, _ in accepted], dtype=float)
    claims = []
    for s in specs:
        cid = s["id"]
        entry: dict[str, Any] = {"id": cid, "statement": s.get("statement", ""), "source": s.get("source", ""),
                                 "class": claim_class(s, data_source), "rule": s.get("rule"), "paper_value": s.get("paper_value")}
        p = pooled_by_id.get(cid)
        if p is not None:
            entry["pooled"] = {k: p.get(k) for k in ("verdict", "verdict_holm", "p_value", "p_holm", "n", "mean",
                                                     "ci", "reason", "class")}
            if p.get("paper_margin") is not None:
                entry["paper_margin"] = p["paper_margin"]
            comp = (p.get("details") or {}).get("comparison") or {}
            if comp.get("share_at_margin") is not None:  # P(one paper-sized experiment shows the paper's margin)
                entry["pooled"]["share_at_margin"] = comp["share_at_margin"]
                entry["pooled"]["share_interval"] = comp.get("share_interval")
            pi = (p.get("details") or {}).get("predictive_interval")
            if pi is not None:
                entry["pooled"]["predictive_interval"] = pi
        if entry["class"] == EVIDENCE:
            verdicts = [rec["verdicts"][cid] for rec, _ in accepted]
            entry["across_worlds"] = robustness(verdicts, x.reshape(len(accepted), len(knob_names)), knob_names)
        claims.append(entry)
    n_run = sum(1 for w in out_worlds if w["status"] == "run")
    return {
        "knobs": list(knob_names),
        "conditioning": {"metrics": metrics, "paper_values": [targets[m] for m in metrics], "alpha": ALPHA,
                         "claims": [s["id"] for s in specs if claim_class(s, data_source) == CONDITIONING]},
        "counts": {"worlds": len(out_worlds), "run": n_run, "accepted": len(accepted),
                   "rejected": n_run - len(accepted),
                   "screened_out": sum(1 for w in out_worlds if w["status"] == "screened out"),
                   "failed": sum(1 for w in out_worlds if w["status"] == "failed"),
                   "not_run": sum(1 for w in out_worlds if w["status"] == "not run"),
                   "pooled_replicates": len(pooled_reps)},
        "robust_share": ROBUST_SHARE,
        "tree_depth": TREE_DEPTH,
        "worlds": out_worlds,
        "claims": claims,
    }


def _num(v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x if math.isfinite(x) else math.nan
