"""How fast the config answers, as processes: `python benchmarks/config_speed.py [--repeats N]`.

Baseline, measured in the same run: `python -c "import hydra"` (a fresh interpreter importing
Hydra, which every composing command pays). Printed, best of N fresh processes each:

1. `python -c "import repro.config"` (the schemas alone);
2. a refused typo, `repro run model.covarance_type=full` (exit 2 before Hydra is imported);
3. `repro run --help` on a cold help cache (the text rendered from the schemas) and warm (served
   from `.cache/cli-help/`), in a temporary copy of `conf/` so the project's cache is untouched;
4. composing the run config in a fresh process once, and after Hydra's own `get_mode` (which
   every command runs first, composing the config only to read ``hydra.mode``): the difference
   is what :mod:`repro.app.hydra_mode` (a patch of Hydra's private `get_mode`) saves a command.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _subprocess_timing import REPRO

ROOT = Path(__file__).resolve().parents[1]

COMPOSITION = """
import time
from hydra._internal.hydra import Hydra
from hydra._internal.utils import create_config_search_path
from hydra.types import RunMode
from repro.config import register
register()
hydra = Hydra.create_main_hydra2(task_name="repro-run", config_search_path=create_config_search_path({conf!r}))
start = time.perf_counter()
if {ask_mode}:  # what Hydra's own _run_hydra does first, only to read hydra.mode
    hydra.get_mode(config_name="run", overrides=[])
hydra.compose_config("run", [], run_mode=RunMode.RUN, with_log_configuration=False)
print(time.perf_counter() - start)
"""


def _composition(conf: Path, env: dict, repeats: int, *, ask_mode: bool) -> float:
    code = COMPOSITION.format(conf=str(conf), ask_mode=ask_mode)
    return min(float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout.split()[-1]) for _ in range(repeats))


def _best(cmd: list[str], repeats: int, *, env: dict, before=None, expect: int = 0) -> float:
    times = []
    for _ in range(repeats):
        if before:
            before()
        start = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
        times.append(time.perf_counter() - start)
        if proc.returncode != expect:
            sys.exit(f"benchmark: `{' '.join(cmd)}` exited {proc.returncode}, expected {expect}:\n{proc.stderr[-2000:]}")
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    n = parser.parse_args().repeats
    with tempfile.TemporaryDirectory() as tmp:
        conf = Path(tmp) / "conf"
        shutil.copytree(ROOT / "conf", conf)
        env = {**os.environ, "REPRO_CONF_DIR": str(conf)}
        help_cache = Path(tmp) / ".cache"
        baseline = _best([sys.executable, "-c", "import hydra"], n, env=env)
        config = _best([sys.executable, "-c", "import repro.config"], n, env=env)
        typo = _best([str(REPRO), "run", "model.covarance_type=full"], n, env=env, expect=2)
        cold = _best([str(REPRO), "run", "--help"], n, env=env, before=lambda: shutil.rmtree(help_cache, ignore_errors=True))
        warm = _best([str(REPRO), "run", "--help"], n, env=env)
        once = _composition(conf, env, n, ask_mode=False)
        twice = _composition(conf, env, n, ask_mode=True)
    rows = [
        ("python -c 'import hydra'", baseline, "(baseline)"),
        ("python -c 'import repro.config'", config, f"({config / baseline:.2f}x the baseline)"),
        ("repro run model.covarance_type=full", typo, f"({typo / baseline:.2f}x the baseline; refused, exit 2)"),
        ("repro run --help, cold help cache", cold, f"({cold / baseline:.2f}x the baseline)"),
        ("repro run --help, warm help cache", warm, f"({warm / baseline:.2f}x the baseline)"),
        ("compose the run config once", once, "(with repro.app.hydra_mode)"),
        ("get_mode, then compose (Hydra's own)", twice, f"({twice - once:+.3f} s: what repro.app.hydra_mode saves)"),
    ]
    for name, seconds, note in rows:
        print(f"{name:<38} {seconds:6.3f} s {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
