"""``repro calibrate target=realism``: match the generator to real hands' statistics.

The search itself is :func:`repro.realism_calibration.calibrate_realism` (core, realism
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

from repro.atomic import write_json_atomic, write_text_atomic
from repro.errors import ConfigError
from repro.paths import project_root
from repro.provenance import git_state
from repro.realism_calibration import SEARCH_SEED, calibrate_realism, preset_text
from repro.realism_evidence import real_lexicon_statistics, realism_evidence

__all__ = ["REALISTIC_PRESET", "REALISM_CALIBRATION_FILE", "calibrate_to_realism", "realistic_preset_path"]

log = logging.getLogger("repro.app.calibrate")

REALISTIC_PRESET = "realistic.yaml"
"""The realism-calibrated preset: ``conf/data/realistic.yaml`` (``data=realistic``)."""
REALISM_CALIBRATION_FILE = "realism_calibration.json"


def realistic_preset_path(conf: str | Path) -> Path:
    """Where ``data=realistic`` lives under the project's ``conf/``."""
    return Path(conf) / "data" / REALISTIC_PRESET


def calibrate_to_realism(settings, out_dir: str | Path, *, conf: str | Path) -> dict[str, Any]:
    """``repro calibrate target=realism``: match the generator to real hands' statistics.

    Reads the real clips (``settings.lexicon`` or the fetched lexicon), runs
    :func:`repro.realism_calibration.calibrate_realism` (realism statistics only: no feature,
    silhouette or accuracy is computed), and writes into ``out_dir`` the preset
    (``realistic.yaml``), ``realism_calibration.json`` (knobs, objectives, trace) and
    ``realism.json`` (the evidence the report's realism section reads). With
    ``settings.install`` the preset is also installed as ``conf/data/realistic.yaml``.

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
    started = time.time()
    real, info = real_lexicon_statistics(settings.lexicon, hand=settings.hand)
    if real is None:
        raise ConfigError(f"realism.lexicon: {info['missing']}")
    result = calibrate_realism(real, seed=settings.seed, videos_per_gesture=settings.videos_per_gesture,
                               rounds=settings.rounds)
    git = git_state()
    where = Path(info["path"])
    try:  # a preset names project files relative to the project, not to this machine
        where = where.absolute().relative_to(project_root().absolute())
    except ValueError:
        pass
    note = (f"{info['clips']} clips, {info['languages']} languages, {settings.hand} hand, 2-D ({where}); "
            + ("noise statistics on non-interpolated languages" if info["noise_certified"]
               else "noise statistics on all clips (interpolated languages not determinable)"))
    text = preset_text(result, provenance=f"repro calibrate target=realism, {time.strftime('%Y-%m-%d')}, "
                       f"commit {(git['commit'] or 'unknown')[:12]}{' (dirty)' if git['dirty'] else ''}.", real_note=note)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    evidence = realism_evidence(result.config, real=real, real_info=info,
                                videos_per_gesture=settings.videos_per_gesture)
    k = result.knobs
    report = {
        "target": "realism", "seed": result.seed, "check_seed": result.seed + 1, "real": info,
        "knobs": {"xy_noise_px": k.xy_noise_px, "frame_dropout": k.frame_dropout,
                  "landmark_dropout": k.landmark_dropout, "rest_curl": k.rest_curl},
        "objective_search": result.objective, "objective_check": result.check_objective,
        "objective_uncalibrated": result.baseline_objective, "evaluations": result.evaluations,
        "trace": [{"knob": n, "value": v, "objective": o} for n, v, o in result.trace],
        "seconds": round(time.time() - started, 1),
    }
    write_json_atomic(evidence, out_dir / "realism.json")
    write_text_atomic(text, out_dir / REALISTIC_PRESET)
    if settings.install:
        target = realistic_preset_path(conf)
        target.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(text, target)
        report["installed"] = str(target)
    write_json_atomic(report, out_dir / REALISM_CALIBRATION_FILE)
    log.info("calibrate target=realism: %d candidates, objective %.3f (uncalibrated) -> %.3f (check seed %d); "
             "wrote %s%s", result.evaluations, result.baseline_objective, result.check_objective, result.seed + 1,
             out_dir / REALISTIC_PRESET, f" and installed {report['installed']}" if settings.install else
             " (realism.install=true installs it as conf/data/realistic.yaml)")
    return report
