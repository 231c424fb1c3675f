"""How real is the synthetic hand? `python benchmarks/realism.py [--write] [--seed S]`.

Prints every realism statistic (:mod:`repro.realism.statistics`) of the real fingerspelling clips
(``make real-hands``; right hand, 2-D image coordinates) next to the default generator's and the
committed realism-calibrated preset's (``conf/data/realistic.yaml``), both in the same space and
at the same rate as the real clips (projected to the image, re-timed by the lexicon's
per-language factors: :func:`repro.realism.distance.synthetic_statistics`), with each
synthetic set's distance to the real one (:func:`repro.realism.distance.distance_to_real`: the
Wasserstein-1 distance of the per-clip values, for the missing rate the difference of the rates
within clips that show the hand), its Kolmogorov-Smirnov statistic, whether the preset is the
nearer, and each set's missing rate with its standard error. Synthetic sets: 20 clips per gesture of the view-matched gestures (wave, push) on each of
4 seeds of the search range, pooled (>= 100000, disjoint from reported seeds and from the
search's own).

A second, native-rate reference (``make dancer``: ``examples/dancer.avi`` of musicalgestures
1.32.0, GPL-3.0-or-later, 25 fps, no labels) goes through MediaPipe (``.venv-mediapipe``) when
both are there; its runs of tracked frames (:func:`repro.realism.statistics.tracked_segments`) give the noise
statistics (bone CV, bone-length autocorrelation, jitter), set beside the synthetic sets re-timed
from 30 to 25 fps only. Skipped, with the reason, otherwise.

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

import numpy as np

from repro.app.calibrate_realism import calibrate_to_realism, realistic_preset_path
from repro.config import RealismCalibrationSettings
from repro.realism.statistics import (
    NOISE_STATISTICS, STATISTICS, compare, missing_rate, missing_rate_se, sequence_statistics, summary, tracked_segments,
)
from repro.realism.calibration import SEARCH_SEED, SEEDS_PER_CANDIDATE, apply_overrides
from repro.realism.distance import MATCHED, distance_to_real, objective, pooled_statistics
from repro.realism.evidence import real_lexicon_statistics
from repro.synth.generate import GeneratorConfig

ROOT = Path(__file__).resolve().parents[1]
PRESET = realistic_preset_path(ROOT / "conf")
DANCER = ROOT / ".cache" / "dancer" / "dancer.avi"
NOISE = [name for name in STATISTICS if name in NOISE_STATISTICS]


def dancer_statistics(path: Path = DANCER) -> tuple[dict | None, str, float | None]:
    """Noise statistics of dancer.avi's tracked runs (MediaPipe image landmarks in pixels), a
    description and its frame rate; or None, why not, None."""
    from repro.video.mediapipe_backend import INSTALL_HINT, mediapipe_available, run_mediapipe
    from repro.config.video import MediaPipeConfig

    if not path.is_file():
        return None, f"{path} absent (run `make dancer`)", None
    cfg = MediaPipeConfig(python=str(ROOT / ".venv-mediapipe" / "bin" / "python"))
    if not mediapipe_available(cfg):
        return None, f"no MediaPipe environment ({INSTALL_HINT})", None
    t0 = time.perf_counter()
    r = run_mediapipe(path, cfg)
    px = r.image[..., :2] * np.array([r.info["width"], r.info["height"]], dtype=float)
    seqs, lengths = tracked_segments(px)
    stats = sequence_statistics(seqs, lengths=lengths)
    return stats, (f"dancer.avi: {len(r.image)} frames at {r.info['fps']:g} fps, a hand in {r.found.mean():.1%}; "
                   f"{len(lengths)} tracked runs of >= 8 frames ({int(lengths.sum())} frames); MediaPipe "
                   f"{time.perf_counter() - t0:.1f} s"), float(r.info["fps"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rerun the calibration and write the preset")
    parser.add_argument("--seed", type=int, default=SEARCH_SEED + 20,
                        help=f"first of the {SEEDS_PER_CANDIDATE} seeds of the printed synthetic sets")
    parser.add_argument("--no-dancer", action="store_true", help="skip the dancer.avi reference")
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
    seeds = list(range(args.seed, args.seed + SEEDS_PER_CANDIDATE))
    configs = {"default": base}
    for name, path in (("preset", PRESET), ("candidate", args.candidate)):
        if path is not None and path.exists():
            configs[name] = apply_overrides(base, yaml.safe_load(path.read_text())["synth"])
    sets = {name: pooled_statistics(cfg, seeds=seeds, time_factors=factors) for name, cfg in configs.items()}
    print(f"\nseeds {seeds[0]}-{seeds[-1]} pooled; per statistic: median [q10, q90] (n); d = distance to the real clips "
          "(W1; missing rate: difference of the rates), KS")
    _table(real, sets, STATISTICS)
    print("* matched by the calibration; the others are reported only")
    # the missing rate's order against the default is within its sampling error: show the error
    print("missing rate of the clips that show the hand, +- standard error (clips independent): "
          + " | ".join(f"{name} {missing_rate(v):.4f} +- {missing_rate_se(v):.4f}"
                       for name, v in {"real": real, **sets}.items()))
    for name, values in sets.items():
        print(f"objective ({name}): {objective(real, values):.3f}")

    if args.no_dancer:
        return 0
    dancer, note, fps = dancer_statistics()
    print(f"\nnative-rate reference: {note}")
    if dancer is None:
        return 0
    # the synthetic clips (30 fps) re-timed to the dancer's rate only: no lexicon compression
    native = {name: pooled_statistics(cfg, seeds=seeds, time_factors=[GeneratorConfig().fps / fps])
              for name, cfg in configs.items()}
    print(f"noise statistics, dancer.avi against the synthetic sets at {fps:g} fps (same seeds):")
    _table(dancer, native, NOISE, real_name="dancer")
    return 0


def _table(real, sets, names, real_name="real") -> None:
    real_sum = summary(real, names=names)
    header = f"{'statistic':<21} {real_name:>32}"
    for name in sets:
        header += f" | {name:>40}"
    print(header + " | nearer than default")
    for stat in names:
        r = real_sum[stat]
        line = f"{stat + ('*' if stat in MATCHED else ''):<21} {r['median']:>8.4f} [{r['q10']:.4f}, {r['q90']:.4f}] ({r['n']:>3})"
        w = {}
        for name, values in sets.items():
            s = summary(values, names=[stat])[stat]
            w[name] = distance_to_real(values, real, names=[stat])[stat]
            ks = compare(values, real, names=[stat])[stat].ks
            line += f" | {s['median']:>8.4f} d {w[name]:>8.4f} KS {ks:>5.3f} (n {s['n']:>3})"
        line += " | " + " ".join(f"{n}: {'yes' if w[n] < w['default'] else 'no'}" for n in w if n != "default")
        print(line)


if __name__ == "__main__":
    sys.exit(main())
