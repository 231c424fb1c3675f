"""``repro calibrate target=realism``: match the generator to real hands' statistics.

The search itself is :func:`repro.realism.calibration.calibrate_realism` (core, realism
statistics only); this module reads the real clips, writes the preset ``realistic.yaml``,
``realism_calibration.json`` and the evidence ``realism.json`` into the run directory, and
installs the preset into ``conf/data/`` on request. ``repro calibrate`` (:mod:`repro.app.calibrate`)
dispatches here for ``target=realism``.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

from repro.store.atomic import write_json_atomic, write_text_atomic
from repro.errors import ConfigError
from repro.paths import project_root
from repro.run.provenance import git_state
from repro.realism.calibration import KNOB_RANGES, SEARCH_SEED, apply_overrides, calibrate_realism
from repro.realism.distance import MATCHED
from repro.realism.preset import preset_text
from repro.realism.evidence import json_ready, real_lexicon_statistics, realism_evidence
from repro.synth.generate import GeneratorConfig

__all__ = ["REALISTIC_PRESET", "REALISM_CALIBRATION_FILE", "calibrate_to_realism", "realistic_preset_path"]

log = logging.getLogger("repro.app.calibrate")

REALISTIC_PRESET = "realistic.yaml"
"""The realism-calibrated preset: ``conf/data/realistic.yaml`` (``data=realistic``)."""
REALISM_CALIBRATION_FILE = "realism_calibration.json"


def realistic_preset_path(conf: str | Path) -> Path:
    """Where ``data=realistic`` lives under the project's ``conf/``."""
    return Path(conf) / "data" / REALISTIC_PRESET


def _start(settings, conf: str | Path, ranges) -> tuple[Any, str, list[int]]:
    """The search's start: ``None`` (the generator's defaults), or the ``synth`` settings of the
    preset ``settings.base`` with a header line saying so and the seeds it was fitted on."""
    if settings.base is None:
        return None, "", []
    import yaml

    path = Path(conf) / "data" / f"{settings.base}.yaml"
    if not path.is_file():
        raise ConfigError(f"realism.base: no data preset {path}; expected a name under {Path(conf) / 'data'}, "
                          "e.g. realistic")
    body = yaml.safe_load(path.read_text()) or {}
    if not isinstance(body.get("synth"), dict):
        raise ConfigError(f"realism.base: {path} has no synth: settings to start from")
    seeds = [int(x) for x in body.get("calibration_seeds") or []]
    note = (f"Refined from data={settings.base} (as committed before this fit; its calibration seeds "
            f"{seeds[0]}-{seeds[-1]} kept) over {list(ranges)}, the other knobs as there; judged "
            f"against the generator's defaults." if seeds else
            f"Refined from data={settings.base} over {list(ranges)}, the other knobs as there; judged against "
            f"the generator's defaults.")
    return apply_overrides(GeneratorConfig(), body["synth"]), note, seeds


def calibrate_to_realism(settings, out_dir: str | Path, *, conf: str | Path) -> dict[str, Any]:
    """``repro calibrate target=realism``: match the generator to real hands' statistics.

    Reads the real clips (``settings.lexicon`` or the fetched lexicon), runs
    :func:`repro.realism.calibration.calibrate_realism` (realism statistics only: no feature,
    silhouette or accuracy is computed), and writes into ``out_dir`` the preset
    (``realistic.yaml``), ``realism_calibration.json`` (knobs, objectives, trace) and
    ``realism.json`` (the evidence the report's realism section reads). With
    ``settings.install`` the preset is also installed as ``conf/data/realistic.yaml`` -- only
    if it is closer to the real hands than the uncalibrated generator on every matched
    statistic; otherwise the report says which were not, and nothing is installed.

    Parameters
    ----------
    settings : RealismCalibrationSettings
    out_dir : path-like
        The run directory.
    conf : path-like
        The project's ``conf/``.
    """
    if settings.seed < SEARCH_SEED:
        raise ConfigError(f"realism.seed must be >= {SEARCH_SEED} (disjoint from the reported seeds), got {settings.seed}")
    unknown = sorted(set(settings.accept_not_closer) - set(MATCHED))
    if unknown:
        raise ConfigError(f"realism.accept_not_closer: {unknown} are not matched statistics; expected some of {list(MATCHED)}")
    unknown = sorted(set(settings.knobs) - set(KNOB_RANGES))
    if unknown:
        raise ConfigError(f"realism.knobs: {unknown} are not realism knobs; expected some of {list(KNOB_RANGES)}")
    ranges = {k: KNOB_RANGES[k] for k in settings.knobs} if settings.knobs else KNOB_RANGES
    base, base_note, prior_seeds = _start(settings, conf, ranges)
    started = time.time()
    real, info = real_lexicon_statistics(settings.lexicon, hand=settings.hand)
    if real is None:
        raise ConfigError(f"realism.lexicon: {info['missing']}")
    factors = list(info.get("time_factors", {}).values()) or None
    result = calibrate_realism(real, seed=settings.seed, videos_per_gesture=settings.videos_per_gesture,
                               candidates=settings.candidates, rounds=settings.rounds, time_factors=factors,
                               seeds_per_candidate=settings.seeds_per_candidate, base=base, ranges=ranges,
                               reference=GeneratorConfig() if base is not None else None)
    git = git_state()
    where = Path(info["path"])
    try:  # a preset names project files relative to the project, not to this machine
        where = where.absolute().relative_to(project_root().absolute())
    except ValueError:
        pass
    note = (f"{info['clips']} clips, {info['languages']} languages, {settings.hand} hand, "
            f"2-D image coordinates ({where}); "
            + ("noise statistics on non-interpolated languages" if info["noise_certified"]
               else "noise statistics on all clips (interpolated languages not determinable)"))
    text = preset_text(result, accepted=list(settings.accept_not_closer), provenance=f"repro calibrate target=realism, {time.strftime('%Y-%m-%d')}, "
                       f"commit {(git['commit'] or 'unknown')[:12]}{' (dirty)' if git['dirty'] else ''}.", real_note=note,
                       base_note=base_note, prior_seeds=prior_seeds)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    evidence = realism_evidence(result.config, real=real, real_info=info,
                                videos_per_gesture=settings.videos_per_gesture, time_factors=factors)
    report = {
        "target": "realism", "seed": result.seed, "seeds": list(result.seeds), "check_seeds": list(result.check_seeds),
        "real": info,
        "knobs": result.knobs.as_dict(), "knob_ranges": {k: list(v) for k, v in ranges.items()},
        "base": settings.base,
        "consistent_ranges": {k: list(v) for k, v in result.consistent_ranges.items()},
        "time_factors": list(result.time_factors) if result.time_factors else None,
        "objective_search": result.objective, "objective_check": result.check_objective,
        "objective_uncalibrated": result.baseline_objective, "evaluations": result.evaluations,
        "distances": {name: {"calibrated": result.distances[name]["distance"],
                             "uncalibrated": result.baseline_distances[name]["distance"],
                             "closer": name not in result.not_closer} for name in result.distances},
        "not_closer": result.not_closer, "closer_on_every_matched": result.closer_on_every_matched,
        "trace": [{"knobs": k, "objective": o, "wasserstein": w} for k, o, w in result.trace],
        "seconds": round(time.time() - started, 1),
    }
    for name, d in report["distances"].items():
        log.info("  %-20s distance to real: calibrated %.4g, uncalibrated %.4g%s", name, d["calibrated"], d["uncalibrated"],
                 "" if d["closer"] else f"  NOT CLOSER ({result.not_closer[name]})")
    write_json_atomic(evidence, out_dir / "realism.json")
    write_text_atomic(text, out_dir / REALISTIC_PRESET)
    missed = sorted(set(result.not_closer) & set(MATCHED))
    accepted = sorted(set(missed) & set(settings.accept_not_closer))
    report["accepted_not_closer"] = accepted
    if settings.install and set(missed) <= set(accepted):
        target = realistic_preset_path(conf)
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(text, target)
        report["installed"] = str(target)
    elif settings.install:
        report["not_installed"] = (f"not closer than the uncalibrated generator on {sorted(set(missed) - set(accepted))}"
                                   " (realism.accept_not_closer names the ones accepted)")
        log.warning("calibrate target=realism: preset NOT installed: %s (it is in %s)", report["not_installed"],
                    out_dir / REALISTIC_PRESET)
    write_json_atomic(json_ready(report), out_dir / REALISM_CALIBRATION_FILE)
    log.info("calibrate target=realism: %d candidates, objective %.3f (uncalibrated) -> %.3f (check seeds %s); "
             "wrote %s%s", result.evaluations, result.baseline_objective, result.check_objective, list(result.check_seeds),
             out_dir / REALISTIC_PRESET, f" and installed {report['installed']}" if "installed" in report else
             "" if settings.install else " (realism.install=true installs it as conf/data/realistic.yaml)")
    return report
