"""Results do not change under refactoring, nor from one x86-64 CPU to another: a small real
config, run cold and from a warm stage cache, against the results and files recorded in
tests/golden/. Decisions (mapping, verdicts, counts, labels, the dataset's hash) must be equal;
floats equal to tests/numerics.py's FLOAT_RTOL (docs/determinism.md says why). Regenerate only
for a deliberate change of results: ``python tests/test_golden.py --record`` (and say why in
the commit)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
GOLDEN_DIR = HERE / "golden"
GOLDEN = GOLDEN_DIR / "small_run.json"
sys.path.insert(0, str(HERE))

from numerics import FLOAT_RTOL, assert_same_csv, assert_same_values  # noqa: E402

# Two configs: the default protocol, and one that exercises the other paths of the pipeline
# (lopo folds, sklearn backend, k-means++ init, temporal features, sum-of-log-prob voting).
CASES = {
    "default": [],
    "variants": ["eval=lopo", "model.backend=sklearn", "model.init_params=k-means++", "features=temporal",
                 "voting=sum_log_prob", "seed=2"],
}
CSV_FILES = ("features.csv", "em_trace.csv", "silhouette_samples.csv")
JSON_FILES = ("model.json",)
RESULT_PARTS = ("metrics", "undefined", "claims", "mapping", "contingency", "confusion", "predictions",
                "em_starts", "dataset_sha256", "reviewer_notes", "lopo", "table2")


def fingerprint(results: dict) -> dict:
    """What of a run's results.json must be the same for the same config and seed (wall-clock
    metrics, and verdicts of claims on them, vary with the machine's load)."""
    from repro.run.experiment import TIMING_METRICS

    out = {part: results[part] for part in RESULT_PARTS if part in results}
    out["metrics"] = {k: v for k, v in results["metrics"].items() if k not in TIMING_METRICS}
    out["claims"] = {c["id"]: c["verdict"] for c in results["claims"] if c.get("metric") not in TIMING_METRICS}
    return json.loads(json.dumps(out))  # tuples -> lists, as the recorded JSON holds them


def _run(name: str, out: Path, cache_dir: Path | None) -> dict:
    from conftest import SMALL, compose

    from repro.store.cache import StageCache
    from repro.run.pipeline import run_pipeline

    cfg = compose("run", SMALL + CASES[name])
    cache = StageCache(cache_dir, enabled=True, verify=True) if cache_dir else None
    return fingerprint(run_pipeline(cfg, out, cache=cache))


def _assert_run_matches(name: str, got: dict, out: Path, expected: dict, what: str) -> None:
    assert sorted(got) == sorted(expected), f"{name} ({what}): parts {sorted(set(got) ^ set(expected))}"
    for part in expected:
        assert_same_values(got[part], expected[part], f"{name} ({what}): {part}")
    for file in CSV_FILES:
        assert_same_csv(out / file, GOLDEN_DIR / name / file, f"{name} ({what}): {file}")
    for file in JSON_FILES:
        assert_same_values(json.loads((out / file).read_text()),
                           json.loads((GOLDEN_DIR / name / file).read_text()), f"{name} ({what}): {file}")


@pytest.mark.parametrize("name", sorted(CASES))
def test_results_are_the_recorded_ones(name, tmp_path):
    expected = json.loads(GOLDEN.read_text())[name]
    cold = _run(name, tmp_path / "cold", tmp_path / "cache")
    _assert_run_matches(name, cold, tmp_path / "cold", expected, "cold")
    warm = _run(name, tmp_path / "warm", tmp_path / "cache")
    _assert_run_matches(name, warm, tmp_path / "warm", expected, "warm cache")


def test_the_comparison_catches_a_changed_decision_or_float(tmp_path):
    """The tolerant comparison still fails on a swapped label or a float moved by 1e-8."""
    expected = json.loads(GOLDEN.read_text())["default"]
    swapped = json.loads(json.dumps(expected))
    first, second = sorted(swapped["mapping"])[:2]
    swapped["mapping"][first], swapped["mapping"][second] = swapped["mapping"][second], swapped["mapping"][first]
    with pytest.raises(AssertionError, match="mapping"):
        assert_same_values(swapped["mapping"], expected["mapping"], "mapping")
    moved = dict(expected["metrics"], silhouette_train=expected["metrics"]["silhouette_train"] * (1 + 1e-8))
    with pytest.raises(AssertionError, match="silhouette_train"):
        assert_same_values(moved, expected["metrics"], "metrics")
    text = (GOLDEN_DIR / "default" / "features.csv").read_text().splitlines()
    header, row = text[0].split(","), text[1].split(",")
    row[header.index("component")] = str((int(row[header.index("component")]) + 1) % 4)
    (tmp_path / "features.csv").write_text("\n".join([text[0], ",".join(row), *text[2:]]) + "\n")
    with pytest.raises(AssertionError, match="component"):
        assert_same_csv(tmp_path / "features.csv", GOLDEN_DIR / "default" / "features.csv", "features.csv")


# --------------------------------------------------------------------------- another CPU, emulated

# A child process fits the golden default config and prints its decisions and model. Under
# OpenBLAS kernels of an older CPU and numpy's dispatch without its newest SIMD paths, the
# log-likelihoods of EM starts that reach one optimum differ in the last bits; before the
# start tie rule and the canonical order, that flipped which start was kept and the labels.
_FIT = """
import json, sys
sys.path.insert(0, {tests!r})
from conftest import SMALL, compose
from repro.run.experiment import fit_experiment
exp = fit_experiment(compose("run", SMALL))
clf = exp.classifier
print(json.dumps({{
    "mapping": clf.mapping_.tolist(), "contingency": clf.contingency_.tolist(),
    "best_start": clf.best_start_, "components": exp.decision["components"].tolist(),
    "predicted": exp.predicted.tolist(), "counts": exp.decision["counts"].tolist(),
    "means": clf.means_.tolist(), "start_lls": clf.start_log_likelihoods_.tolist(),
    "blas": sorted({{d.get("architecture") for d in __import__("threadpoolctl").threadpool_info()}} - {{None}}),
}}))
"""
# (OpenBLAS core type, numpy features to switch off, numpy feature the core type needs)
EMULATED_CPUS = {
    "haswell": ("Haswell", "X86_V4 AVX512_ICL AVX512_SPR", "X86_V3"),  # AVX2, no AVX-512 (an AMD EPYC)
    "sandybridge": ("Sandybridge", "X86_V3 X86_V4 AVX512_ICL AVX512_SPR", "AVX"),  # AVX only
}


def _fit_in_children(envs: dict[str, dict[str, str]]) -> dict[str, dict]:
    """Each fit in its own child process (all at once), with its extra environment."""
    base = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    base["PYTHONPATH"] = os.pathsep.join([str(HERE.parent / "src"), base.get("PYTHONPATH", "")])
    base["OPENBLAS_NUM_THREADS"] = "1"  # the children share the cores; measured: no effect on the bits
    children = {name: subprocess.Popen([sys.executable, "-c", _FIT.format(tests=str(HERE))], env=base | env,
                                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                for name, env in envs.items()}
    fits = {}
    for name, child in children.items():
        out, err = child.communicate(timeout=300)
        assert child.returncode == 0, f"{name}: {err[-3000:]}"
        fits[name] = json.loads(out.strip().splitlines()[-1])
    return fits


@pytest.mark.slow  # three child processes that import the stack and fit: 10-30 s
def test_decisions_are_the_same_under_another_cpus_kernels():
    from numpy._core._multiarray_umath import __cpu_features__

    emulated = {name: spec for name, spec in EMULATED_CPUS.items() if __cpu_features__.get(spec[2])}
    if not emulated:
        pytest.skip("this CPU has no AVX: no older OpenBLAS kernels to emulate")
    envs = {"native": {}} | {name: {"OPENBLAS_CORETYPE": core, "NPY_DISABLE_CPU_FEATURES": off}
                             for name, (core, off, _) in emulated.items()}
    fits = _fit_in_children(envs)
    native = fits.pop("native")
    for name, fit in fits.items():
        assert fit["blas"] == [emulated[name][0]], f"{name}: OpenBLAS runs {fit['blas']} kernels"
        for key in ("mapping", "contingency", "best_start", "components", "predicted", "counts"):
            assert fit[key] == native[key], f"{name}: {key} differs from the native fit"
        np.testing.assert_allclose(fit["means"], native["means"], rtol=FLOAT_RTOL, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(fit["start_lls"], native["start_lls"], rtol=FLOAT_RTOL, err_msg=name)


if __name__ == "__main__" and "--record" in sys.argv:
    import shutil
    import tempfile

    recorded = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in sorted(CASES):
            out = Path(tmp) / name
            recorded[name] = _run(name, out, None)
            (GOLDEN_DIR / name).mkdir(parents=True, exist_ok=True)
            for file in CSV_FILES + JSON_FILES:
                shutil.copyfile(out / file, GOLDEN_DIR / name / file)
    GOLDEN.write_text(json.dumps(recorded, indent=1, sort_keys=True) + "\n")
    print(f"recorded {GOLDEN} and {', '.join(sorted(CASES))}/ beside it")
