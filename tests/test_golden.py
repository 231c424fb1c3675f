"""Results do not change under refactoring: a small real config, run cold and from a warm stage
cache, against metrics and file hashes recorded from the code before the consolidation refactor
(issue 12). Regenerate only for a deliberate change of results:
``python tests/test_golden.py --record`` (and say why in the commit)."""
from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
GOLDEN = HERE / "golden" / "small_run.json"

# Two configs: the default protocol, and one that exercises the other paths of the pipeline
# (lopo folds, sklearn backend, k-means++ init, temporal features, sum-of-log-prob voting).
CASES = {
    "default": [],
    "variants": ["eval=lopo", "model.backend=sklearn", "model.init_params=k-means++", "features=temporal",
                 "voting=sum_log_prob", "seed=2"],
}
# Known before the refactor: a cached *sklearn-backend* model (GestureGMMClassifier.from_dict)
# gives class probabilities that differ from the fitted one in the last digits (1e-11 relative),
# so Table II's probabilities of a warm run are compared to 1e-9 only. The decisions, metrics
# and files are bit-identical.
_WARM_APPROX = {"variants": ("table2",)}
HASHED_FILES = ("features.csv", "em_trace.csv", "model.json", "silhouette_samples.csv")


def fingerprint(results: dict, out: Path) -> dict:
    """Everything of a run that must be bit-identical for the same config and seed."""
    from repro.experiment import TIMING_METRICS

    metrics = {k: v for k, v in results["metrics"].items() if k not in TIMING_METRICS}
    # a claim on a timing may change its verdict with the machine's load
    claims = {c["id"]: c["verdict"] for c in results["claims"] if c.get("metric") not in TIMING_METRICS}
    files = {name: hashlib.sha256((out / name).read_bytes()).hexdigest()
             for name in HASHED_FILES if (out / name).is_file()}
    return {
        "metrics": metrics, "undefined": results["undefined"], "claims": claims,
        "mapping": results["mapping"], "dataset_sha256": results["dataset_sha256"],
        "reviewer_notes": json.loads(json.dumps(results["reviewer_notes"])),
        "lopo": results["lopo"], "table2": results["table2"], "files": files,
    }


def _leaves(obj, path: str = "") -> dict[str, object]:
    """Nested dicts/lists as {path: leaf} (for a tolerance on the floats only)."""
    if isinstance(obj, dict):
        return {k: v for key, item in obj.items() for k, v in _leaves(item, f"{path}/{key}").items()}
    if isinstance(obj, list):
        return {k: v for i, item in enumerate(obj) for k, v in _leaves(item, f"{path}[{i}]").items()}
    return {path: obj}


def _run(name: str, out: Path, cache_dir: Path | None):
    sys.path.insert(0, str(HERE))
    from conftest import SMALL, compose

    from repro.cache import StageCache
    from repro.pipeline import run_pipeline

    cfg = compose("run", SMALL + CASES[name])
    cache = StageCache(cache_dir, enabled=True, verify=True) if cache_dir else None
    return fingerprint(run_pipeline(cfg, out, cache=cache), out)


@pytest.mark.parametrize("name", sorted(CASES))
def test_results_are_bit_identical_to_the_recorded_ones(name, tmp_path):
    expected = json.loads(GOLDEN.read_text())[name]
    cold = _run(name, tmp_path / "cold", tmp_path / "cache")
    warm = _run(name, tmp_path / "warm", tmp_path / "cache")
    for part in expected:
        assert cold[part] == expected[part], f"{name}: {part} changed"
        if part in _WARM_APPROX.get(name, ()):
            got, want = _leaves(warm[part]), _leaves(expected[part])
            assert got.keys() == want.keys(), f"{name}: {part} changed shape (warm cache)"
            for path, value in want.items():
                assert got[path] == (pytest.approx(value, rel=1e-9) if isinstance(value, float) else value), path
        else:
            assert warm[part] == expected[part], f"{name}: {part} changed (warm cache)"


if __name__ == "__main__" and "--record" in sys.argv:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        recorded = {name: _run(name, Path(tmp) / name, None) for name in sorted(CASES)}
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(recorded, indent=1, sort_keys=True) + "\n")
    print(f"recorded {GOLDEN}")
