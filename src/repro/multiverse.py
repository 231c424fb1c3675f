"""Verdicts about the paper over a declared multiverse of plausible generators, not one world.

A *world* is one setting of the generator knobs the paper does not fix (person variability,
sensor difficulty, motion amplitude, training persons, tests per person, anatomy and tracker
noise); a multiverse is a seeded space-filling design over their ranges
(:func:`design`, ``scipy.stats.qmc`` Sobol or Latin hypercube). Each world is run with the
paper's protocol for several replicate seeds, each replicate one experiment of the paper's size.

**Conditioning, not calibration** (:func:`condition`). The paper's Table III training
silhouettes (0.6244 GMM, 0.6081 baseline) are an observation of the paper's world. A world is
*accepted* when a paper-sized experiment in it makes that observation plausible: rejection ABC
whose tolerance is the world's own predictive spread -- the normal-theory 95 % prediction region
of one new experiment from the world's ``n`` replicates of the ``k`` conditioning statistics
(mean ``m``, sample covariance ``S``): accepted iff
``(n (n - k)) / (k (n - 1) (n + 1)) * (y - m)' S^-1 (y - m) <= F_{0.95}(k, n - k)``
(Hotelling's prediction region; the p-value of the same F statistic is reported, and
``exp(-d2 / 2)`` as the Gaussian kernel weight, for information only). Nothing is tuned: the
tolerance follows from each world's replicates and the level ``1 - ALPHA``.

**Posterior-predictive checks** (:func:`judge_multiverse`). Every other measured claim is judged
by the rules of :mod:`repro.claims` (:func:`repro.claims.judge_claims`, Holm beside them) on the
replicates of all accepted worlds pooled: the predictive distribution of ONE paper-sized
experiment whose world is drawn from the accepted worlds (every accepted world contributes the
same number of seeds, so the pool weighs the worlds equally).

**Robust or world-dependent** (:func:`robustness`). Per measured claim, the share of accepted
worlds giving each verdict (each world judged alone, raw verdict); *robust* when one verdict
holds in at least :data:`ROBUST_SHARE` of them, else *depends on the world*, with the knob that
decides it: the knob of largest impurity importance in a depth-:data:`TREE_DEPTH`
scikit-learn decision tree of the per-world verdict on the knob values (``random_state=0``;
ties by knob order), and the tree's first split.

The core of the multiverse: arrays, dicts and :class:`~repro.config.multiverse.MultiverseConfig`;
no Hydra, no files.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
from scipy import stats as sstats
from scipy.stats import qmc

from repro.claims import EVIDENCE, evidence_class, judge_claims
from repro.claims.estimands import ALPHA
from repro.config.multiverse import DesignMethod, MultiverseConfig
from repro.errors import ConfigError

__all__ = [
    "ROBUST_SHARE", "TREE_DEPTH", "CONDITIONING", "DEPENDS", "Knob", "knobs_of", "design", "Conditioning",
    "condition", "conditioning_targets", "effect", "robustness", "judge_multiverse", "RULE_TEXT",
]

ROBUST_SHARE = 0.9
"""A verdict is robust when at least this share of the accepted worlds gives it."""
TREE_DEPTH = 2
"""Depth of the decision tree that names the deciding knob of a world-dependent verdict."""
CONDITIONING = "conditioning"
"""The evidence class of the claims the worlds are conditioned on (never counted)."""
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


# --------------------------------------------------------------------------- the design


@dataclass(frozen=True)
class Knob:
    """One axis: its name, range and whether it takes integer values (inclusive ends)."""

    name: str
    target: str
    low: float
    high: float
    integer: bool = False
    scale: bool = False


def knobs_of(cfg: MultiverseConfig, realism_ranges: Mapping[str, tuple[float, float]] | None = None) -> list[Knob]:
    """The knobs of a multiverse config, ranges resolved and checked (one line naming the field).

    ``realism_ranges``: where ``range_from: realism`` looks (default
    :data:`repro.realism.calibration.KNOB_RANGES`).
    """
    if realism_ranges is None:
        from repro.realism.calibration import KNOB_RANGES as realism_ranges  # the one place those bounds live
    if not cfg.knobs:
        raise ConfigError(f"multiverse '{cfg.name}': knobs is empty; expected at least one knob with a range")
    out, seen = [], set()
    for i, k in enumerate(cfg.knobs):
        where = f"multiverse '{cfg.name}' knobs[{i}]"
        if not k.name or not k.target:
            raise ConfigError(f"{where}: expected a name and a target (a path under data.synth, or 'variability')")
        if k.name in seen:
            raise ConfigError(f"{where}: knob name '{k.name}' is used twice")
        seen.add(k.name)
        low, high = k.low, k.high
        if k.range_from is not None:
            if k.range_from != "realism":
                raise ConfigError(f"{where} ({k.name}).range_from: expected 'realism', got '{k.range_from}'")
            key = k.target.rsplit(".", 1)[-1]
            if key not in realism_ranges:
                raise ConfigError(f"{where} ({k.name}): range_from realism, but '{key}' is not one of "
                                  f"{sorted(realism_ranges)}")
            if low is not None or high is not None:
                raise ConfigError(f"{where} ({k.name}): give either range_from or low/high, not both")
            low, high = realism_ranges[key]
        if low is None or high is None:
            raise ConfigError(f"{where} ({k.name}): expected low and high (or range_from: realism)")
        low, high = float(low), float(high)
        if not (math.isfinite(low) and math.isfinite(high)) or low > high:
            raise ConfigError(f"{where} ({k.name}): expected finite low <= high, got [{low}, {high}]")
        if k.integer and (low != int(low) or high != int(high)):
            raise ConfigError(f"{where} ({k.name}): an integer knob needs integer low/high, got [{low}, {high}]")
        out.append(Knob(k.name, k.target, low, high, bool(k.integer), bool(k.scale)))
    return out


def _round(x: float) -> float:
    """Six significant digits: the value a world is run with is the value it is recorded with."""
    return float(f"{x:.6g}")


def design(knobs: Sequence[Knob], n: int, *, method: DesignMethod | str = DesignMethod.sobol,
           seed: int = 0) -> list[dict[str, float]]:
    """``n`` worlds: knob name -> value, from a scrambled, seeded ``scipy.stats.qmc`` design.

    Sobol points are the first ``n`` of the scrambled sequence (balanced when ``n`` is a power
    of two); an integer knob's unit interval is cut into ``high - low + 1`` equal cells.
    Same knobs, ``n``, method and seed give the same worlds on any machine (values rounded to
    six significant digits).
    """
    method = DesignMethod(getattr(method, "value", method))
    d = len(knobs)
    if n < 1 or d < 1:
        raise ConfigError(f"a design needs n >= 1 worlds and >= 1 knob, got n={n}, {d} knobs")
    if method is DesignMethod.sobol:
        sampler = qmc.Sobol(d, scramble=True, seed=np.random.default_rng(seed))
        m = int(math.ceil(math.log2(n)))
        u = sampler.random_base2(m)[:n]
    else:
        u = qmc.LatinHypercube(d, seed=np.random.default_rng(seed)).random(n)
    worlds = []
    for row in u:
        w = {}
        for k, x in zip(knobs, row):
            if k.integer:
                cells = int(k.high - k.low) + 1
                w[k.name] = float(min(int(k.low) + int(math.floor(x * cells)), int(k.high)))
            else:
                w[k.name] = _round(k.low + float(x) * (k.high - k.low))
        worlds.append(w)
    return worlds


# --------------------------------------------------------------------------- conditioning


@dataclass(frozen=True)
class Conditioning:
    """How plausible a paper-sized experiment of one world makes the observed values."""

    accepted: bool
    p_value: float | None
    d2: float | None
    """Mahalanobis distance squared of the observation to the replicates' mean (sample covariance)."""
    statistic: float | None
    """The F statistic ``n (n - k) / (k (n - 1) (n + 1)) d2``."""
    critical: float | None
    """``F_{1-alpha}(k, n - k)``: accepted iff ``statistic <= critical``."""
    kernel_weight: float | None
    n: int
    means: list[float]
    sds: list[float]
    reason: str

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def condition(values: np.ndarray | Sequence[Sequence[float]], observed: Sequence[float], *,
              alpha: float = ALPHA) -> Conditioning:
    """Accept or reject one world (rejection ABC, Hotelling's prediction region; module docstring).

    Parameters
    ----------
    values : (n, k) array
        The world's replicates of the ``k`` conditioning statistics (rows with a missing value
        are dropped).
    observed : sequence of k floats
        The paper's values.
    """
    x = np.asarray(values, dtype=float)
    y = np.asarray(observed, dtype=float)
    if x.ndim != 2 or x.shape[1] != y.size:
        raise ValueError(f"values must be (n, {y.size}), got {x.shape}")
    x = x[np.all(np.isfinite(x), axis=1)]
    n, k = x.shape
    means = x.mean(axis=0).tolist() if n else [math.nan] * k
    sds = x.std(axis=0, ddof=1).tolist() if n > 1 else [math.nan] * k
    if n < k + 2:
        return Conditioning(False, None, None, None, None, None, n, means, sds,
                            f"{n} replicate(s): at least {k + 2} are needed for a prediction region of {k} statistic(s)")
    cov = np.atleast_2d(np.cov(x, rowvar=False, ddof=1))
    diff = y - x.mean(axis=0)
    d2 = float(diff @ np.linalg.pinv(cov, hermitian=True) @ diff)
    if not np.all(np.linalg.eigvalsh(cov) > 1e-15 * max(1.0, float(np.trace(cov)))):
        # a degenerate world (a statistic without spread) makes only its own values plausible
        acc = bool(np.allclose(diff, 0.0))
        return Conditioning(acc, 1.0 if acc else 0.0, d2, None, None, math.exp(-d2 / 2), n, means, sds,
                            "the replicates have no spread in some direction: accepted only at their exact mean")
    stat = n * (n - k) / (k * (n - 1) * (n + 1)) * d2
    p = float(sstats.f.sf(stat, k, n - k))
    crit = float(sstats.f.isf(alpha, k, n - k))
    acc = p > alpha
    reason = (f"Mahalanobis d2 {d2:.3g} over n={n} replicates: F = {stat:.3g} vs F_{1 - alpha:g}({k}, {n - k}) = "
              f"{crit:.3g}, p = {p:.3g}: {'accepted' if acc else 'rejected'}")
    return Conditioning(acc, p, d2, stat, crit, math.exp(-d2 / 2), n, means, sds, reason)


def conditioning_targets(specs: Iterable[Mapping[str, Any]], data_source: str = "synthetic") -> dict[str, float]:
    """metric -> paper value of the point claims of evidence class ``conditioning``."""
    out = {}
    for s in specs:
        if _class(s, data_source) == CONDITIONING and _value(s.get("rule")) == "predictive":
            out[str(s["metric"])] = float(s["paper_value"])
    return out


def _value(v: Any) -> Any:
    return getattr(v, "value", v)


def _class(spec: Mapping[str, Any], data_source: str) -> str:
    return evidence_class(spec, data_source=data_source)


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
    specs = [{k: _value(v) for k, v in dict(s).items()} for s in specs]
    targets = conditioning_targets(specs, data_source)
    if not targets:
        raise ConfigError("no claim of evidence class 'conditioning' with rule 'predictive' in the claims: "
                          "nothing to condition the worlds on")
    metrics = list(targets)
    measured = {s["id"] for s in specs if _class(s, data_source) == EVIDENCE}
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
                                 "class": _class(s, data_source), "rule": s.get("rule"), "paper_value": s.get("paper_value")}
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
                         "claims": [s["id"] for s in specs if _class(s, data_source) == CONDITIONING]},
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
