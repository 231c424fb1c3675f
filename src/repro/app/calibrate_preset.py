"""The preset ``repro calibrate`` writes (``paper_calibrated.yaml``) and the knob values in it: the
sensor-noise difficulty, and the person variability scale as ``data.synth.persons`` values."""
from __future__ import annotations

import time
from dataclasses import fields
from typing import Any

__all__ = ["PRESET_NAME", "variability_overrides", "preset_text"]

PRESET_NAME = "paper_calibrated.yaml"
"""File name of the preset, in the run directory and (``calibrate.install=true``) in conf/data/."""

_SCALED_SPREADS = ("style_deg", "tilt_deg", "repeat_jitter", "repeat_onset_s", "repeat_position_m")


def variability_overrides(scale: float) -> dict[str, Any]:
    """Person-distribution values with every spread multiplied by ``scale`` (centres kept).

    Returns a nested dict for ``data.synth.persons`` (uniform traits as ``{low, high}``).
    """
    from repro.synth.persons import PersonDistribution, Uniform

    default = PersonDistribution()
    out: dict[str, Any] = {}
    for f in fields(default):
        value = getattr(default, f.name)
        if isinstance(value, Uniform):
            centre, half = (value.low + value.high) / 2, (value.high - value.low) / 2
            out[f.name] = {"low": _round(centre - scale * half), "high": _round(centre + scale * half)}
        elif f.name in _SCALED_SPREADS:
            out[f.name] = _round(value * scale)
    return out


def _round(x: float) -> float:
    return float(f"{x:.6g}")


def preset_text(report: dict, difficulty: float, variability: float | None, claims: list[str], base) -> str:
    """The ``paper_calibrated.yaml`` preset of a calibration ``report`` (:func:`repro.app.calibrate.calibrate`):
    the knob as ``synth`` overrides of the ``base`` data option, the verification in comments."""
    import yaml

    from repro.app.run_record import git_state

    git = git_state()
    # the seeds measured here: a run on this preset refuses them (repro.run.replicates)
    body: dict[str, Any] = {"calibration_seeds": [int(x) for x in report["seeds"]], "calibrated_claims": claims,
                            "synth": {"difficulty": _round(difficulty)}}
    if variability is not None:
        body["synth"]["persons"] = variability_overrides(variability)
    sil = report["verification"]
    lines = [
        "# Synthetic data calibrated to the paper's Table III -- WRITTEN BY `repro calibrate`, do not edit",
        f"# by hand (rerun it). {time.strftime('%Y-%m-%d')}, commit {git['commit'][:12]}"
        f"{' (dirty)' if git['dirty'] == 'true' else ''}.",
        "#",
        f"# Target: mean training silhouette {report['target']} +- {report['tolerance']:.4f} over seeds {report['seeds']}",
        f"# (tolerance: {report['tolerance_rule']}).",
    ]
    if report.get("note"):
        lines += ["# " + line for line in _wrap(report["note"])]
    lines += [
        f"# Knob: {report['knob']} = {report['value']:.6g}"
        + (" (every person-to-person spread of the generator times this; 1 = defaults)" if report["knob"] == "variability" else ""),
        f"# Full pipeline at this preset: silhouette_train mean {report['silhouette_train_mean']:.4f}, "
        f"sd {report['silhouette_train_sd']:.4f}, 95 % CI [{report['silhouette_train_ci'][0]:.4f}, "
        f"{report['silhouette_train_ci'][1]:.4f}] over {len(sil)} seeds;",
        "#   per seed " + ", ".join(f"{v['silhouette_train']:.3f}" for v in sil) + ".",
        "# Claims listed in calibrated_claims are labelled 'calibrated' (agreement by construction:",
        "# they were measured on the data this search tuned); every other claim -- Table IV, the",
        "# real-time accuracy, proposed-vs-baseline -- is an out-of-sample prediction.",
        "defaults:",
        f"  - {_data_option(base)}",
        "  - _self_",
        "",
    ]
    return "\n".join(lines) + yaml.safe_dump(body, sort_keys=False)


def _data_option(base) -> str:
    from hydra.core.hydra_config import HydraConfig

    try:
        choice = HydraConfig.get().runtime.choices.get("data", "synthetic")
    except Exception:
        return "synthetic"
    # a preset calibrated from itself would include itself
    return "synthetic" if choice == "paper_calibrated" else choice


def _wrap(text: str, width: int = 96) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width)
