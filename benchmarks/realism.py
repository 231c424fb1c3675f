"""How real is the synthetic hand? `python benchmarks/realism.py [--write] [--seed S]`.

Prints every realism statistic (:mod:`repro.realism`) of the real fingerspelling clips
(``make real-hands``; right hand, 2-D) next to the uncalibrated generator's and the committed
realism-calibrated preset's (``conf/data/realistic.yaml``), with the two-sample distances
(Wasserstein-1 and Kolmogorov-Smirnov, scipy.stats) of each synthetic set to the real one.
Synthetic sets: 20 clips per gesture of the view-matched gestures (wave, push) on a seed of the
search range (>= 100000, disjoint from reported seeds), plus the uncalibrated generator on all
four gestures for reference.

``--write`` first reruns the calibration and installs the preset, exactly as ``repro calibrate
target=realism realism.install=true`` does (:func:`repro.app.calibrate_realism.calibrate_to_realism`, the one
writer of the preset; a few seconds of one core; its run files go to outputs/realism_calibration/).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from repro.data.lexicon import INTERPOLATION_RULE, lexicon_dir
from repro.data.pose import read_pose
from repro.data.schema import DEFAULT_GESTURES
from repro.realism import STATISTICS, compare, summary
from repro.app.calibrate_realism import calibrate_to_realism, realistic_preset_path
from repro.config import RealismCalibrationSettings
from repro.realism_calibration import (
    MATCHED, SEARCH_SEED, apply_overrides, objective, real_statistics, synthetic_statistics,
)
from repro.synth.generate import GeneratorConfig

ROOT = Path(__file__).resolve().parents[1]
PRESET = realistic_preset_path(ROOT / "conf")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rerun the calibration and write the preset")
    parser.add_argument("--seed", type=int, default=SEARCH_SEED + 10, help="seed of the printed synthetic sets")
    args = parser.parse_args()

    root = lexicon_dir()
    if not (root / "index.csv").exists():
        print(f"skipped: real hands not fetched ({root}); run `make real-hands`")
        return 0
    t0 = time.perf_counter()
    data = read_pose(root, skip_missing_hand=True)
    real, certified = real_statistics(data)
    t_real = time.perf_counter() - t0
    print(f"real: {data.n_videos} clips, {int(data.meta['n_frames'].sum())} frames, "
          f"{data.meta['language'].nunique()} languages ({data.source}); statistics in {t_real:.2f} s")
    if not certified:
        print("note: noise statistics (bone_cv, jitter) use every clip: which languages were "
              f"re-interpolated is not determinable ({INTERPOLATION_RULE})")

    if args.write:
        t0 = time.perf_counter()
        report = calibrate_to_realism(RealismCalibrationSettings(install=True), ROOT / "outputs" / "realism_calibration",
                                      conf=ROOT / "conf")
        took = time.perf_counter() - t0
        print(f"calibration: {report['evaluations']} candidates in {took:.1f} s -> {report['knobs']}; "
              f"objective {report['objective_uncalibrated']:.3f} (uncalibrated) -> {report['objective_check']:.3f}")
        print(f"wrote {report['installed']}")

    base = GeneratorConfig()
    sets = {"uncalibrated": synthetic_statistics(base, seed=args.seed)}
    sets["uncalibrated, 4 gestures"] = synthetic_statistics(base, seed=args.seed, gestures=DEFAULT_GESTURES)
    if PRESET.exists():
        cfg = apply_overrides(base, yaml.safe_load(PRESET.read_text())["synth"])
        sets["calibrated"] = synthetic_statistics(cfg, seed=args.seed)
    real_sum = summary(real)
    print(f"\nseed {args.seed}; per statistic: median [q10, q90]; W1 / KS = distance to the real clips")
    header = f"{'statistic':<14} {'real':>26}"
    for name in sets:
        header += f" | {name:>36}"
    print(header)
    for stat in STATISTICS:
        r = real_sum[stat]
        line = f"{stat + ('*' if stat in MATCHED else ''):<14} {r['median']:>8.4f} [{r['q10']:.4f}, {r['q90']:.4f}]"
        for values in sets.values():
            s = summary(values, names=[stat])[stat]
            d = compare(values, real, names=[stat])[stat]
            line += f" | {s['median']:>8.4f} W1 {d.wasserstein:>8.4f} KS {d.ks:>5.3f} (n {s['n']:>3})"
        print(line)
    print("* matched by the calibration; the others are reported only")
    for name, values in sets.items():
        print(f"objective ({name}): {objective(real, values):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
