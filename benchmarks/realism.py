"""How real is the synthetic hand? `python benchmarks/realism.py [--write] [--seed S]`.

Prints every realism statistic (:mod:`repro.realism`) of the real fingerspelling clips
(``make real-hands``; right hand, 2-D image coordinates) next to the default generator's and the
committed realism-calibrated preset's (``conf/data/realistic.yaml``), both in the same space and
at the same rate as the real clips (projected to the image, re-timed by the lexicon's
per-language factors: :func:`repro.realism_calibration.synthetic_statistics`), with each
synthetic set's Wasserstein-1 / Kolmogorov-Smirnov distance (scipy.stats) to the real one and
whether the preset is the nearer. Synthetic sets: 20 clips per gesture of the view-matched
gestures (wave, push) on a seed of the search range (>= 100000, disjoint from reported seeds and
from the search's own two).

``--write`` first reruns the calibration, exactly as ``repro calibrate target=realism
realism.install=true`` does (:func:`repro.app.calibrate_realism.calibrate_to_realism`, the one
writer of the preset, which installs it only if it is nearer than the default on every matched
statistic); its run files go to outputs/realism_calibration/.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from repro.app.calibrate_realism import calibrate_to_realism, realistic_preset_path
from repro.config import RealismCalibrationSettings
from repro.realism import STATISTICS, compare, summary
from repro.realism_calibration import MATCHED, SEARCH_SEED, apply_overrides, objective, synthetic_statistics
from repro.realism_evidence import real_lexicon_statistics
from repro.synth.generate import GeneratorConfig

ROOT = Path(__file__).resolve().parents[1]
PRESET = realistic_preset_path(ROOT / "conf")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rerun the calibration and write the preset")
    parser.add_argument("--seed", type=int, default=SEARCH_SEED + 10, help="seed of the printed synthetic sets")
    parser.add_argument("--candidate", type=Path, default=None,
                        help="also a preset from a calibration's run directory (its realistic.yaml), e.g. one "
                             "that was not installed")
    args = parser.parse_args()

    t0 = time.perf_counter()
    real, info = real_lexicon_statistics()
    if real is None:
        print(f"skipped: {info['missing']}")
        return 0
    factors = list(info["time_factors"].values()) or None
    print(f"real: {info['clips']} clips, {info['frames']} frames, {info['languages']} languages; statistics in "
          f"{time.perf_counter() - t0:.2f} s")
    if factors:
        print(f"time factors per language (estimated re-timing of the lexicon): {min(factors):.2f}-{max(factors):.2f}, "
              f"synthetic clips re-timed by them in turn")
    if not info["noise_certified"]:
        print(f"note: {info['note']}")

    if args.write:
        t0 = time.perf_counter()
        report = calibrate_to_realism(RealismCalibrationSettings(install=True), ROOT / "outputs" / "realism_calibration",
                                      conf=ROOT / "conf")
        print(f"calibration: {report['evaluations']} candidates in {time.perf_counter() - t0:.1f} s -> {report['knobs']}; "
              f"objective {report['objective_uncalibrated']:.3f} (default) -> {report['objective_check']:.3f}")
        print(report.get("installed") and f"installed {report['installed']}" or f"NOT installed: {report['not_installed']}")

    base = GeneratorConfig()
    sets = {"default": synthetic_statistics(base, seed=args.seed, time_factors=factors)}
    for name, path in (("preset", PRESET), ("candidate", args.candidate)):
        if path is not None and path.exists():
            cfg = apply_overrides(base, yaml.safe_load(path.read_text())["synth"])
            sets[name] = synthetic_statistics(cfg, seed=args.seed, time_factors=factors)
    real_sum = summary(real)
    print(f"\nseed {args.seed}; per statistic: median [q10, q90] (n); W1 / KS = distance to the real clips")
    header = f"{'statistic':<21} {'real':>32}"
    for name in sets:
        header += f" | {name:>38}"
    print(header + " | nearer than default")
    for stat in STATISTICS:
        r = real_sum[stat]
        line = f"{stat + ('*' if stat in MATCHED else ''):<21} {r['median']:>8.4f} [{r['q10']:.4f}, {r['q90']:.4f}] ({r['n']:>3})"
        w = {}
        for name, values in sets.items():
            s = summary(values, names=[stat])[stat]
            d = compare(values, real, names=[stat])[stat]
            w[name] = d.wasserstein
            line += f" | {s['median']:>8.4f} W1 {d.wasserstein:>8.4f} KS {d.ks:>5.3f} (n {s['n']:>3})"
        line += " | " + " ".join(f"{n}: {'yes' if w[n] < w['default'] else 'no'}" for n in w if n != "default")
        print(line)
    print("* matched by the calibration; the others are reported only")
    for name, values in sets.items():
        print(f"objective ({name}): {objective(real, values):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
