"""The config loads fast and refuses a typo before anything heavy: ``import repro.config`` loads
no scikit-learn, scipy, pandas or matplotlib, and a misspelt key is one line naming the
nearest valid key, before Hydra is imported."""
from __future__ import annotations

import subprocess
import sys

import pytest

from repro.app.cli_overrides import override_keys
from repro.config import RunConfig
from repro.errors import ConfigError
from repro.config.validation import check_keys

HEAVY = ("sklearn", "scipy", "pandas", "matplotlib")


def _loaded(code: str) -> tuple[subprocess.CompletedProcess, set[str]]:
    """Run ``code`` in a fresh interpreter; which top-level packages it loaded (last line)."""
    probe = code + "\nimport sys; print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    lines = out.stdout.strip().splitlines()
    return out, set(lines[-1].split()) if lines else set()


def test_import_repro_config_loads_no_heavy_library():
    out, loaded = _loaded("import repro.config")
    assert out.returncode == 0, out.stderr
    assert "repro" in loaded and not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_the_schemas_are_whole_without_the_heavy_libraries():
    # the estimator's parameter rules and the option enums are still there, read on demand
    out, loaded = _loaded(
        "from repro.config import ModelConfig, InitParams, DataConfig\n"
        "assert 'k-means++' in [m.value for m in InitParams]\n"
        "assert DataConfig().synth.splits.people_persons == 50\n"
        "assert callable(ModelConfig._parameter_constraints)")
    assert out.returncode == 0, out.stderr
    assert not loaded & set(HEAVY)


def test_a_typo_is_refused_in_one_line_with_the_nearest_key_before_hydra():
    code = ("from repro.app.cli import main\n"
            "rc = main(['run', 'model.covarance_type=full'])\n"
            "print('RC', rc)")
    out, loaded = _loaded(code)
    assert "RC 2" in out.stdout
    assert out.stderr.count("\n") == 1, out.stderr
    assert "did you mean model.covariance_type?" in out.stderr
    assert "+model" not in out.stderr  # Hydra's suggestion (add the key) is the wrong fix
    assert not loaded & {"hydra", "omegaconf", *HEAVY}, sorted(loaded & {"hydra", "omegaconf", *HEAVY})


@pytest.mark.parametrize("args, keys", [
    (["model.tol=1", "+overwrite=true", "~name", "++seed=3"], ["model.tol", "overwrite", "name", "seed"]),
    (["--cfg", "job", "-m", "hydra.run.dir=x", "hydra/launcher=basic", "data@x=y"], []),
    (["data=synthetic", "seed=1,2"], ["data", "seed"]),
])
def test_override_keys(args, keys):
    assert override_keys(args) == keys


def test_an_unknown_key_deep_in_the_schema_names_where_it_left_the_schema():
    with pytest.raises(ConfigError, match=r"^data\.synth\.sensr is not a config key \(data\.synth has .*"
                                          r"did you mean data\.synth\.sensor\?$"):
        check_keys(RunConfig(), ["data.synth.sensr.depth_noise=1"])
    check_keys(RunConfig(), ["data.synth.sensor.outlier_prob", "paper.claims", "overwrite"], ["overwrite"])
