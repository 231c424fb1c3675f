"""``repro calibrate``: tune the synthetic data so the training silhouette matches Table III.

The paper reports one training Silhouette score (Table III; its value lives in
``conf/paper/claims.yaml`` with every other number of the paper) for its GMM on its own
recordings. Synthetic data has knobs the paper's data does not; calibrating one knob to that
single number makes Table III agree *by construction* and leaves everything else -- Table IV,
the real-time accuracy, the comparison with the baseline -- as out-of-sample predictions. The
preset this writes says so (``calibrated_claims``), and results/claims.md label each claim
``calibrated`` or ``out-of-sample``.

Procedure (every step is measured, nothing assumed):

1. Measure the mean training silhouette over ``calibrate.seeds`` on ``calibrate.difficulty_grid``
   (the sensor noise scale, ``data.synth.difficulty``). If the target lies between two grid
   points, bisect between them.
2. If difficulty alone cannot reach the target, say so, and search the *person variability
   scale* ``v`` instead: every person-to-person spread of the generator (the half-widths of
   the uniform traits around their centres, the style and tilt angles, the repetition jitter)
   multiplied by ``v`` (1 = the generator's defaults, 0 = identical persons). Bisect ``v``.
3. Verify: run the full pipeline at the result for every seed and report its silhouette_train
   (this, not the search objective, is what the preset's comment records).

Every candidate uses the same seeds (common random numbers), so candidates differ only by the
knob. The search objective is the mean over at least :data:`MIN_SEEDS` seeds, and the result is
accepted only if it lies within the tolerance of the target. The tolerance is what the seeds can
resolve: by default the half-width of the 95 % t-interval of a mean over the seeds, from the
seed-to-seed spread measured in step 1 (:func:`derived_tolerance`); a target closer than that
cannot be told from seed noise, and a tolerance below it would tune the knob to the seeds' own
draw (8 seeds and 0.01 against a standard error of about 0.017 did: the preset then gave 0.665
on fresh seeds against the paper's 0.6244). The verification accepts when the target lies inside
the verified mean's own 95 % interval. The preset labels one claim ``calibrated``: the target.
"""
from __future__ import annotations

import json
import logging
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from repro.app.calibrate_preset import PRESET_NAME, preset_text, variability_overrides
from repro.app.calibrate_realism import calibrate_to_realism
from repro.app.progress import Progress
from repro.evaluation.stats import mean_interval
from repro.store.atomic import write_text_atomic

__all__ = ["CALIBRATE_KEYS", "MIN_SEEDS", "calibrate", "derived_tolerance", "training_silhouette"]

CALIBRATE_KEYS = ("calibrate", "target", "realism")
"""Keys of the ``repro calibrate`` config that are the command's, not the calibrated run's."""

log = logging.getLogger("repro.app.calibrate")

MIN_SEEDS = 20
"""Seeds a calibration needs at least: fewer give a mean whose standard error exceeds the
differences the search resolves."""

def derived_tolerance(per_seed: list[list[float]]) -> float:
    """Half-width of the 95 % t-interval of a mean over ``n`` seeds, from the seed-to-seed
    spread pooled over candidates measured on the same seeds (``per_seed``: one row of ``n``
    values per candidate): ``t(0.975, k (n - 1)) * sqrt(mean of the rows' variances) / sqrt(n)``.
    Pooling keeps the knob's effect (the rows' means) out of the spread."""
    from scipy import stats as st

    from repro.evaluation.stats import CONFIDENCE

    rows = [np.asarray(r, dtype=float) for r in per_seed]
    rows = [r[np.isfinite(r)] for r in rows]
    rows = [r for r in rows if r.size >= 2]
    if not rows:
        return float("nan")
    n = min(r.size for r in rows)
    df = sum(r.size - 1 for r in rows)
    var = sum(((r - r.mean()) ** 2).sum() for r in rows) / df
    return float(st.t.ppf(0.5 + CONFIDENCE / 2, df) * np.sqrt(var / n))


def training_silhouette(run_cfg) -> float:
    """silhouette_train of the pipeline's model on ``run_cfg`` -- the same computation as
    :func:`repro.evaluation.protocol._split_metrics`, without the other splits and baselines."""
    from repro.evaluation.metrics import silhouette
    from repro.run.experiment import fit_experiment

    exp = fit_experiment(run_cfg)
    train = exp.mask("train")
    points = exp.classifier.points(exp.normalised[train])
    labels = exp.decision["components"][train].reshape(-1)
    score, reason = silhouette(points, labels, metric=run_cfg.metrics.silhouette_metric)
    if score is None:
        return float("nan")
    return score


def _bisect(f: Callable[[float], float], lo: float, hi: float, f_lo: float, f_hi: float, target: float,
            tol: float, max_evals: int, trace: list) -> tuple[float, float] | None:
    """Bisection for f(x) = target on [lo, hi] with f(lo), f(hi) on opposite sides."""
    best = min(((lo, f_lo), (hi, f_hi)), key=lambda p: abs(p[1] - target))
    for _ in range(max_evals):
        if abs(best[1] - target) <= tol / 2:  # well inside the tolerance: stop
            break
        mid = (lo + hi) / 2
        f_mid = f(mid)
        trace.append((mid, f_mid))
        if abs(f_mid - target) < abs(best[1] - target):
            best = (mid, f_mid)
        if (f_mid - target) * (f_lo - target) > 0:
            lo, f_lo = mid, f_mid
        else:
            hi, f_hi = mid, f_mid
    return best if abs(best[1] - target) <= tol else None


def _claim_value(cfg, claim_ids) -> float:
    """The paper's value of the first calibrated claim (conf/paper/claims.yaml)."""
    from repro.errors import ConfigError

    claims = {c.id: c for c in cfg.paper.claims}
    if not claim_ids or claim_ids[0] not in claims or claims[claim_ids[0]].paper_value is None:
        raise ConfigError(f"calibrate.target is null and calibrate.calibrated_claims[0] ({claim_ids[:1]}) "
                          "names no claim with a paper_value in paper.claims")
    return float(claims[claim_ids[0]].paper_value)


@contextmanager
def _quiet_fits() -> Iterator[None]:
    """Each of the search's hundreds of fits logs its stages (``repro.run.experiment``,
    ``repro.run.stages``, ...) at INFO: raise the ``repro`` logger to WARNING while searching,
    unless DEBUG was asked for (``-v``), and keep this module's own INFO lines."""
    root, own = logging.getLogger("repro"), log
    if root.isEnabledFor(logging.DEBUG):
        yield
        return
    saved = root.level, own.level
    root.setLevel(logging.WARNING)
    own.setLevel(logging.INFO)
    try:
        yield
    finally:
        root.setLevel(saved[0])
        own.setLevel(saved[1])


def calibrate(cfg, out_dir: str | Path, *, conf: str | Path) -> dict[str, Any]:
    """Run the search described in the module docstring; write the preset and ``calibration.json``.

    Parameters
    ----------
    cfg : DictConfig
        The composed ``calibrate`` config (a run config plus ``calibrate``).
    out_dir : path-like
        Run directory: ``calibration.json``, the preset ``paper_calibrated.yaml`` and the
        verification runs.
    conf : path-like
        The project's ``conf/``: ``calibrate.install=true`` copies the preset to
        ``conf/data/paper_calibrated.yaml`` (or ``calibrate.output``); nothing in it is
        written otherwise.

    Progress: a line at most every few seconds (fits done, ETA: :mod:`repro.app.progress`),
    on a terminal or not; each fit's stage logs are DEBUG-only (``-v``) during the search.
    """
    with _quiet_fits(), Progress(0, "calibrate", unit="fits", logger=log, growing=True) as bar:
        return _calibrate(cfg, out_dir, conf=conf, bar=bar)


def _calibrate(cfg, out_dir: str | Path, *, conf: str | Path, bar) -> dict[str, Any]:
    # bar: the progress of the fits (its total grows as bisection steps are taken)
    from omegaconf import OmegaConf

    from repro.config import CalibrationTarget, RunConfig
    from repro.errors import ConfigError

    if cfg.get("target") in (CalibrationTarget.realism, CalibrationTarget.realism.value):
        return calibrate_to_realism(OmegaConf.to_object(cfg.realism), out_dir, conf=conf)
    s = OmegaConf.to_object(cfg.calibrate)
    base = OmegaConf.create(OmegaConf.to_container(cfg, resolve=False))
    with __import__("omegaconf").open_dict(base):
        for key in CALIBRATE_KEYS:
            base.pop(key, None)
        base.tracking.enabled = False
        base.cache.enabled = False  # 100s of candidate datasets would only fill the disk
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seeds = list(s.seeds)
    if len(set(seeds)) < MIN_SEEDS:
        raise ConfigError(f"calibrate.seeds: {len(set(seeds))} distinct seed(s), expected at least {MIN_SEEDS} "
                          "(the target is a mean over seeds; fewer cannot resolve it from seed noise)")
    claims = list(s.calibrated_claims)
    if len(claims) > 1:
        raise ConfigError(f"calibrate.calibrated_claims: {claims}, expected one claim (the search's target, "
                          f"{claims[0]}); the others were never a target and would be labelled calibrated")
    started = time.time()
    n_fits = 0

    def run_config(seed: int, difficulty: float | None, variability: float | None) -> RunConfig:
        c = base.copy()
        c.seed = seed
        if difficulty is not None:
            c.data.synth.difficulty = difficulty
        if variability is not None:
            c.data.synth.persons = OmegaConf.merge(c.data.synth.persons, variability_overrides(variability))
        obj = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(RunConfig), c))
        return obj

    def fit(seed, difficulty, variability) -> float:
        value = training_silhouette(run_config(seed, difficulty, variability))
        bar.update()
        return value

    def objective(difficulty: float | None = None, variability: float | None = None) -> tuple[float, list[float]]:
        nonlocal n_fits
        if bar.n + len(seeds) > bar.total:  # bisection steps are not known in advance
            bar.total = bar.n + len(seeds)
        per_seed = [fit(seed, difficulty, variability) for seed in seeds]
        n_fits += len(per_seed)
        mean = float(np.mean(per_seed))
        log.debug("calibrate: difficulty=%s variability=%s -> mean silhouette_train %.4f (seeds %s)",
                 difficulty, variability, mean, np.round(per_seed, 3).tolist())
        return mean, per_seed

    target = s.target if s.target is not None else _claim_value(cfg, s.calibrated_claims)
    report: dict[str, Any] = {"target": target, "seeds": seeds}

    # 1. difficulty
    grid = sorted(s.difficulty_grid)
    bar.total = len(grid) * len(seeds)  # the first phase is known: ETA from the first fits
    response = []
    for d in grid:
        mean, per_seed = objective(difficulty=d)
        response.append({"difficulty": d, "mean": mean, "per_seed": per_seed})
    report["difficulty_response"] = response
    se_tol = derived_tolerance([r["per_seed"] for r in response])
    if s.tolerance is not None and s.tolerance < se_tol:
        raise ConfigError(
            f"calibrate.tolerance={s.tolerance} is below what {len(seeds)} seeds resolve: the 95 % half-width of "
            f"a mean over them is {se_tol:.4f} (seed-to-seed spread over the difficulty grid); leave it null "
            "(derived) or add seeds")
    tol = se_tol if s.tolerance is None else float(s.tolerance)
    report["tolerance"] = tol
    report["tolerance_derived"] = se_tol
    report["tolerance_rule"] = ("half-width of the 95 % t-interval of the mean over the seeds (seed-to-seed spread "
                                "pooled over the difficulty grid)" if s.tolerance is None else "calibrate.tolerance")
    means = [r["mean"] for r in response]
    knob, value, result = None, None, None
    trace: list = []
    for (d0, m0), (d1, m1) in zip(zip(grid, means), zip(grid[1:], means[1:])):
        if (m0 - target) * (m1 - target) <= 0:
            found = _bisect(lambda d: objective(difficulty=d)[0], d0, d1, m0, m1, target, tol, s.max_evals, trace)
            if found:
                knob, value, result = "difficulty", found[0], found[1]
                break
    report["difficulty_reaches_target"] = knob == "difficulty"
    if knob is None:
        note = (
            f"data.synth.difficulty alone cannot reach {target}: over {grid} the mean training "
            f"silhouette stays within [{min(means):.4f}, {max(means):.4f}] (sensor noise is small "
            "next to person-to-person variation); searching the person variability scale instead"
        )
        log.warning("calibrate: %s", note)
        report["note"] = note
        # 2. person variability, at the config's own difficulty
        lo, hi = s.variability_bounds
        f_lo, _ = objective(variability=lo)
        f_hi, _ = objective(variability=hi)
        report["variability_bounds_response"] = {str(lo): f_lo, str(hi): f_hi}
        if (f_lo - target) * (f_hi - target) > 0:
            raise ConfigError(
                f"calibrate: neither difficulty ({min(means):.4f}..{max(means):.4f}) nor the person "
                f"variability scale on [{lo}, {hi}] ({f_lo:.4f}, {f_hi:.4f}) brackets the target "
                f"{target}; widen calibrate.variability_bounds"
            )
        found = _bisect(lambda v: objective(variability=v)[0], lo, hi, f_lo, f_hi, target, tol, s.max_evals, trace)
        if found is None:
            raise ConfigError(
                f"calibrate: bisection of the variability scale did not get within {tol} of {target} in "
                f"{s.max_evals} steps (trace {trace}); the response is not smooth enough -- add seeds"
            )
        knob, value, result = "variability", found[0], found[1]
    report["search_trace"] = [{"x": x, "mean": m} for x, m in trace]
    report["knob"] = knob
    report["value"] = value

    # 3. verify with the full pipeline
    from repro.app.extensions import EXTENSIONS
    from repro.run.pipeline import run_pipeline

    difficulty = value if knob == "difficulty" else float(base.data.synth.difficulty)
    variability = value if knob == "variability" else None
    verify = []
    bar.total = bar.n + len(seeds)
    bar.set_description("calibrate (verify)")
    for seed in seeds:
        res = run_pipeline(run_config(seed, difficulty, variability), out_dir / f"verify_seed{seed}",
                           extensions=EXTENSIONS)
        bar.update()
        m = res["metrics"]
        verify.append({k: m.get(k) for k in ("silhouette_train", "baseline_silhouette_train", "silhouette_test",
                                               "baseline_silhouette_test", "accuracy_test", "accuracy_people")})
        verify[-1]["seed"] = seed
    sil = np.array([v["silhouette_train"] for v in verify], dtype=float)
    report["verification"] = verify
    report["silhouette_train_mean"] = float(sil.mean())
    report["silhouette_train_sd"] = float(sil.std(ddof=1))
    verified = mean_interval(sil)
    report["silhouette_train_ci"] = [verified.low, verified.high]
    # the target inside the verified mean's 95 % interval (and within the search's tolerance)
    report["within_tolerance"] = bool(abs(sil.mean() - target) <= tol and verified.low <= target <= verified.high)
    report["fits"] = n_fits + len(seeds)
    report["seconds"] = round(time.time() - started, 1)
    if not report["within_tolerance"]:
        raise ConfigError(
            f"calibrate: the full pipeline gives mean silhouette_train {sil.mean():.4f} (95 % CI "
            f"[{verified.low:.4f}, {verified.high:.4f}]) at {knob}={value}, not within {tol:.4f} of {target}"
        )
    preset = preset_text(report, difficulty, variability, claims[:1], base)
    write_text_atomic(preset, out_dir / PRESET_NAME)
    report["preset"] = str(out_dir / PRESET_NAME)
    if s.install:  # only on request: the installed preset is a committed file
        installed = Path(s.output) if s.output else Path(conf) / "data" / PRESET_NAME
        installed.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(preset, installed)
        report["installed"] = str(installed)
    (out_dir / "calibration.json").write_text(json.dumps(report, indent=1) + "\n")
    log.info("calibrate: %s=%.6g gives mean silhouette_train %.4f (sd %.4f, %d seeds); wrote %s%s",
             knob, value, sil.mean(), sil.std(ddof=1), len(seeds), report["preset"],
             f" and installed it as {report['installed']}" if s.install else
             " (calibrate.install=true installs it into conf/data/)")
    return report
