"""The ``conf/data/realistic.yaml`` preset a realism calibration writes: its knobs as ``synth``
overrides, the matched statistics and real targets as comments."""
from __future__ import annotations

from typing import Sequence

from repro.realism.calibration import PERSON_KNOBS, SENSOR_KNOBS, RealismCalibration
from repro.realism.distance import MATCHED, VIEW_MATCHED_GESTURES
from repro.realism.statistics import STATISTICS

__all__ = ["preset_text"]


def _g(x: float) -> str:
    return f"{x:.4g}"


def _seed_range(seeds: Sequence[int]) -> str:
    return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0]) if seeds else "-"


def preset_text(result: RealismCalibration, *, provenance: str, real_note: str, accepted: Sequence[str] = (),
                base_note: str = "", prior_seeds: Sequence[int] = ()) -> str:
    """The ``conf/data/realistic.yaml`` preset: the knobs as ``synth`` overrides of the
    synthetic defaults, with matched statistics and real targets recorded as comments (the
    data config's schema has no free-form keys). ``base_note`` says what a refinement started
    from; ``prior_seeds``, the seeds that start was fitted on, stay calibration seeds."""
    import yaml  # PyYAML comes with Hydra; only the shell writes presets

    k = result.knobs
    cfg = result.config
    rate = ("re-timed like the real clips (factors " + ", ".join(_g(f) for f in sorted(set(result.time_factors)))
            + ")") if result.time_factors else "at the generator's native rate"
    lines = [
        "# Synthetic data whose hands match real MediaPipe hand statistics -- WRITTEN BY `repro calibrate",
        "# target=realism realism.install=true` (repro.realism.calibration.calibrate_realism); rerun, do not edit.",
        f"# {provenance}",
        *([f"# {base_note}"] if base_note else []),
        f"# Real targets: {real_note}",
        f"# Search: seeds {_seed_range(result.seeds)} pooled per candidate (disjoint from reported seeds 0-99),",
        f"# {result.evaluations} candidates (Latin hypercube rounds), gestures {list(VIEW_MATCHED_GESTURES)} (palm",
        f"# towards the camera); checked on seeds {_seed_range(result.check_seeds)}. Synthetic points in image",
        f"# coordinates, {rate}.",
        f"# Objective (sum of distance / real 10-90% spread over {list(MATCHED)}; distance: W1 of the",
        "# per-clip values, for dropout_rate the difference of the missing rates within clips that show the hand):",
        f"#   uncalibrated {_g(result.baseline_objective)} -> calibrated {_g(result.check_objective)}.",
        "# statistic: real median [q10, q90] | calibrated median | distance calibrated (uncalibrated) | KS",
    ]
    for name in STATISTICS:
        r, s = result.real_summary[name], result.synth_summary[name]
        d, b = result.distances[name], result.baseline_distances[name]
        tag = "matched" if name in MATCHED else "reported, not matched"
        rate = (f" (missing rate {_g(d['rate'])} / {_g(b['rate'])}, real {_g(d['rate_real'])})"
                if "rate" in d else "")
        lines.append(
            f"#   {name} ({tag}): {_g(r['median'])} [{_g(r['q10'])}, {_g(r['q90'])}] | {_g(s['median'])} | "
            f"{_g(d['distance'])} ({_g(b['distance'])}){rate} | {_g(d['ks'])}"
        )
    if result.not_closer:
        lines.append("# Not closer than the uncalibrated generator:")
        lines += [f"#   {name}{' (accepted: realism.accept_not_closer)' if name in accepted else ''}: {why}"
                  for name, why in result.not_closer.items()]
    lines.append("# Knob ranges within 25 % of the best objective (realism-consistent):")
    lines += [f"#   {name}: [{_g(lo)}, {_g(hi)}]" for name, (lo, hi) in result.consistent_ranges.items()]
    lines += [
        "# Depth noise (sensor.depth_noise_coeff) stays at the RealSense-class default: the real",
        "# z is flat, nothing here measures it. Person hand size is not tuned",
        "# (scale-free statistics cannot see it). No silhouette or accuracy was computed.",
    ]
    body = {
        "defaults": ["synthetic", "_self_"],
        # the preset matches hand statistics, not a claim: no calibrated_claims; runs on it
        # save the realism evidence (realism.json) for the report
        "realism_evidence": True,
        # the search and check seeds: a run on one of them is refused (repro.run.replicates)
        "calibration_seeds": sorted({int(x) for x in (*prior_seeds, *result.seeds, *result.check_seeds)})
        or [int(result.seed)],
        "synth": {
            "sensor": {name: float(getattr(k, name)) for name in SENSOR_KNOBS},
            "persons": {
                "rest_curl": {"low": cfg.persons.rest_curl.low, "high": cfg.persons.rest_curl.high},
                **{name: float(getattr(k, name)) for name in PERSON_KNOBS},
            },
        },
    }
    return "\n".join(lines) + "\n" + yaml.safe_dump(body, sort_keys=False)
