"""Shared fixtures: real configs composed from conf/ (as `repro` composes them) and small runs."""
from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from warm_repro import run_repro

# A suite started in the background of a non-interactive shell inherits SIGINT ignored, and so would
# every command it starts; the Ctrl-C tests need the default disposition (a handler is reset to it
# across exec, an ignored signal is not).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"

# Small but complete data: every split and gesture present, a few seconds per run.
SMALL = [
    "data.synth.n_frames=60",
    "data.synth.splits.train_persons=3",
    "data.synth.splits.train_videos_per_gesture=6",
    "data.synth.splits.test_videos_per_gesture=2",
    "data.synth.splits.people_persons=6",
    "data.synth.splits.people_gestures_per_person=2",
    "data.min_valid_frames=20",
    "metrics.timing_repeats=1",
]


def compose(config_name: str = "run", overrides: list[str] | None = None, *, as_object: bool = True):
    """Compose a real config from conf/ with Hydra, as the CLI does."""
    from hydra import compose as hydra_compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    from repro.config import register

    register()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = hydra_compose(config_name=config_name, overrides=list(overrides or []))
    return OmegaConf.to_object(cfg) if as_object else cfg


@pytest.fixture
def small_run_config():
    """A composed RunConfig on small synthetic data (extra overrides appended)."""

    def make(*extra: str):
        return compose("run", SMALL + list(extra))

    return make


def run_cli(*args: str, cwd: Path | None = None, env: dict | None = None, timeout: float = 600):
    """Run `repro ARGS` in a child process (forked from a pre-imported server: tests/warm_repro.py);
    returns its args, returncode, stdout, stderr (and max_rss_kib) like CompletedProcess."""
    return run_repro(*args, cwd=cwd or ROOT, env=env, timeout=timeout)


# --------------------------------------------------------------------------- tracking / cache isolation

@pytest.fixture(scope="session", autouse=True)
def _isolated_tracking_and_cache(tmp_path_factory):
    """Keep every test (and every `repro` subprocess, which inherits the environment) out of
    the project's mlruns.db and .cache/: one MLflow store and one stage cache per session."""
    base = tmp_path_factory.mktemp("session-store")
    old = {k: os.environ.get(k) for k in ("MLFLOW_TRACKING_URI", "REPRO_CACHE_DIR")}
    os.environ["MLFLOW_TRACKING_URI"] = f"sqlite:///{base / 'mlruns.db'}"
    os.environ["REPRO_CACHE_DIR"] = str(base / "cache")
    yield
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(scope="session")
def mlflow_template_db(tmp_path_factory):
    """An empty, migrated MLflow SQLite store, built once per session (migrations take
    1.5-5 s); tests copy it instead of creating their own."""
    path = tmp_path_factory.mktemp("mlflow-template") / "mlruns.db"
    from mlflow import MlflowClient

    MlflowClient(tracking_uri=f"sqlite:///{path}").search_experiments(max_results=1)
    return path


@pytest.fixture
def tracking_env(tmp_path, mlflow_template_db):
    """A private MLflow store and stage cache for one test, as environment variables (also
    set in this process); returns them as a dict for `run_cli(env=...)`."""
    import shutil

    db = tmp_path / "mlruns.db"
    shutil.copyfile(mlflow_template_db, db)
    env = {"MLFLOW_TRACKING_URI": f"sqlite:///{db}", "REPRO_CACHE_DIR": str(tmp_path / "cache")}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    yield env
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


# --------------------------------------------------------------------------- slow tests

SLOW_TESTS_FILE = Path(__file__).with_name("slow_tests.txt")


def pytest_collection_modifyitems(config, items):
    """Mark the measured-long tests of tests/slow_tests.txt slow (one list, with its timings),
    beside those marked in their modules; `make test-fast` deselects them with -m "not slow"."""
    listed = {line.split("#")[0].strip() for line in SLOW_TESTS_FILE.read_text().splitlines()} - {""}
    for item in items:
        if item.nodeid in listed:
            item.add_marker(pytest.mark.slow)
    # A renamed or deleted test would silently stop being slow: an id of a collected file that
    # names no collected test is an error (unless node ids were selected, which collects part of a file).
    if any("::" in str(arg) for arg in config.args):
        return
    collected_files = {item.nodeid.split("::")[0] for item in items}
    collected = {item.nodeid for item in items}
    stale = sorted(i for i in listed if i.split("::")[0] in collected_files and i not in collected)
    if stale:
        raise pytest.UsageError(f"{SLOW_TESTS_FILE.name} lists tests that do not exist: {', '.join(stale)}")


def require_real_hands():
    """The fetched real-hands lexicon's directory, or skip the test (``make real-hands`` fetches it;
    ``make test`` does, so CI always runs these)."""
    from repro.data.lexicon import lexicon_dir

    root = lexicon_dir()
    if not (root / "index.csv").exists():
        pytest.skip(f"real hands not fetched ({root}): run `make real-hands`")
    return root


@pytest.fixture(scope="session")
def real_hands():
    """The real lexicon read once per session (every sequence with a right hand)."""
    from repro.data.pose import read_pose

    return read_pose(require_real_hands(), skip_missing_hand=True)
