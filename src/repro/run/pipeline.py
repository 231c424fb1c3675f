"""The paper's recognition experiment, stage by stage, from a :class:`~repro.config.RunConfig`.

data -> features -> normalisation -> GMM (fit on train) -> mapping -> voting
(:mod:`repro.run.experiment`) -> optional robot tasks of the recognised gestures
(a stage the ``repro`` command provides, :mod:`repro.run.extensions`) -> metrics, baselines, claims (:mod:`repro.evaluation.protocol`) -> reviewer
notes (:mod:`repro.evaluation.notes`) -> files (:mod:`repro.run.outputs`, listed once in :mod:`repro.run.manifest`). ``results.json`` is written last and atomically, so its presence
means the run completed (a failed run leaves no results.json).

With a :class:`~repro.store.cache.StageCache`, each deterministic stage is looked up by its content
key before it is computed (:func:`repro.run.stages.cached_stage`); results.json ``cache`` records
the key of every stage and whether it was a hit. Timing metrics are always measured afresh.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from repro.store.cache import CacheEntry, StageCache
from repro.claims import summary_line
from repro.config import RUN_KEY_EXCLUDE, RunConfig, as_plain
from repro.evaluation.protocol import evaluate, judge
from repro.data.load import source_of
from repro.run.experiment import Experiment, fit_experiment, run_key
from repro.run.extensions import Extensions
from repro.evaluation.notes import reviewer_notes
from repro.run.outputs import write_outputs
from repro.run.provenance import package_versions, run_provenance
from repro.realism.evidence import real_lexicon_statistics, realism_evidence
from repro.run.replicates import replicate_seeds, run_replicates
from repro.run.stages import cached_stage, timed

__all__ = ["run_pipeline", "realism_stage"]

log = logging.getLogger("repro.run.pipeline")


def realism_stage(exp: Experiment, results: dict[str, Any], cfg: RunConfig) -> dict[str, Any]:
    """The realism evidence of ``realism.json`` (:mod:`repro.realism.evidence`); its headline
    (objective per synthetic set, whether real hands were there) goes into results.json."""
    with timed(exp.timings, "realism"):
        real, info = real_lexicon_statistics()
        evidence = realism_evidence(cfg.data.synth, real=real, real_info=info)
    results["realism"] = {"file": "realism.json", "real_fetched": real is not None,
                          "objective": evidence["objective"], "seed": evidence["seed"]}
    if real is None:
        results.setdefault("warnings", []).append(f"realism evidence without real hands: {info['missing']}")
    return evidence


def _notes_stage(exp: Experiment, cfg: RunConfig, metrics: dict, cache: StageCache | None):
    """Reviewer notes (two extra fits on the same landmarks), cached under the data key and
    the whole run config: they depend on every stage, and on nothing that is timed."""
    plain = {k: v for k, v in as_plain(cfg).items() if k not in RUN_KEY_EXCLUDE}
    return cached_stage(
        cache, "notes", config=plain, inputs={"data": exp.cache["data"]["key"]},
        compute=lambda: reviewer_notes(exp, cfg, metrics),
        save=lambda value: CacheEntry(data={"notes": value[0]},
                                      frames={"samples": value[1]} if value[1] is not None else {}),
        load=lambda entry: (entry.data["notes"], entry.frames.get("samples")), record=exp.cache,
    )


def _stages(cfg: RunConfig, seeds: list[int], cache: StageCache | None, extensions: Extensions):
    """The stages in order: fit, robot, evaluate, replicates, reviewer notes."""
    exp = fit_experiment(cfg, cache=cache, extensions=extensions)
    robot = None
    if cfg.robot.enabled:  # once, on the headline seed (its replicates are episodes)
        robot = extensions.stage("robot").run(exp, cfg, cache)
    results = evaluate(exp, cfg, cache=cache, extra_metrics=robot["metrics"] if robot else None,
                       extensions=extensions)
    results["run_key"] = run_key(cfg, extensions)
    if robot is not None:
        results["robot"] = robot
    if len(seeds) > 1:
        with timed(exp.timings, "replicates"):
            others = run_replicates(cfg, seeds, cache=cache, workers=cfg.eval.workers, progress=_log_progress,
                                    extensions=extensions)
        headline = {"seed": seeds[0], "metrics": results["metrics"], "undefined": results["undefined"]}
        results["replicates"] = [headline] + others
        results["claims"] = judge(cfg, [r["metrics"] for r in results["replicates"]],
                                  [r["undefined"] for r in results["replicates"]])
    samples = None
    if cfg.notes.enabled:
        with timed(exp.timings, "notes"):
            results["reviewer_notes"], samples = _notes_stage(exp, cfg, results["metrics"], cache)
    else:
        results["reviewer_notes"] = {"enabled": False, "reason": "notes.enabled=false"}
    return results, exp, samples


def run_pipeline(cfg: RunConfig, out_dir: str | os.PathLike, *, cache: StageCache | None = None,
                 extensions: Extensions | None = None) -> dict[str, Any]:
    """Run the whole experiment and write its files to ``out_dir``; return the results dict.

    Parameters
    ----------
    cfg : RunConfig
    out_dir : path-like
    cache : StageCache, optional
        Stage cache to read and fill; ``None`` computes every stage.
    extensions : Extensions, optional
        Data sources and optional stages besides the core's (:mod:`repro.run.extensions`): the
        ``repro`` command passes its video source, detection probe and robot stage.
    """
    extensions = extensions or Extensions()
    extensions.check(cfg)  # a source or stage nobody provided is refused before any work
    source_of(cfg.data.source.value, extensions)
    seeds = replicate_seeds(cfg)  # refuses calibration seeds before any work
    # One BLAS/OpenMP thread: the fits are small, and threads only add spin-waiting on a busy
    # machine and a machine-dependent summation order.
    with threadpool_limits(1):
        results, exp, samples = _stages(cfg, seeds, cache, extensions)
    # the realism evidence depends on the generator, not on the seeds (it has its own seed)
    realism = realism_stage(exp, results, cfg) if cfg.data.realism_evidence else None
    results["provenance"] = run_provenance("run")
    results["config"] = as_plain(cfg)
    results["versions"] = package_versions()
    results["timings"] = {k: round(v, 4) for k, v in exp.timings.items()}
    write_outputs(exp, results, cfg, Path(out_dir), cache=cache, silhouette_samples=samples, realism=realism)
    m = results["metrics"]
    log.info(
        "silhouette train %s / test %s (baseline %s / %s); accuracy test %s, people %s (seed %d)",
        _short(m.get("silhouette_train")), _short(m.get("silhouette_test")),
        _short(m.get("baseline_silhouette_train")), _short(m.get("baseline_silhouette_test")),
        _short(m.get("accuracy_test")), _short(m.get("accuracy_people")), cfg.seed,
    )
    log.info("over %d seed(s): %s", len(seeds), summary_line(results["claims"]))
    log.info("results in %s", out_dir)
    return results


def _log_progress(done: int, total: int, seed: int) -> None:
    log.info("[replicates] seed %d done (%d of %d)", seed, done, total)


def _short(v) -> str:
    return "-" if v is None else f"{v:.4f}"
