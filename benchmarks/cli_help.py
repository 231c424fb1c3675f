"""`repro run --help` wall time next to `python -c "import hydra"` (the baseline), as processes.

Target (issue 13): `repro run --help` under 1 s. Measured cold (help cache emptied: the schemas
are imported and the text rendered once) and warm (the text served from .cache/cli-help/),
best of N runs each, in the same run as the baseline.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

from repro import paths
from repro.app import cli_help

REPEATS = 5


def _best(cmd: list[str], *, before=None) -> float:
    times = []
    for _ in range(REPEATS):
        if before:
            before()
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> int:
    repro = str(Path(sys.executable).with_name("repro"))
    cache = paths.project_root() / ".cache" / cli_help.CACHE_SUBDIR
    baseline = _best([sys.executable, "-c", "import hydra"])
    cold = _best([repro, "run", "--help"], before=lambda: shutil.rmtree(cache, ignore_errors=True))
    warm = _best([repro, "run", "--help"])
    print(f"python -c 'import hydra'     {baseline:6.3f} s (baseline)")
    print(f"repro run --help, cold cache  {cold:6.3f} s ({cold / baseline:.1f}x the baseline)")
    print(f"repro run --help, warm cache  {warm:6.3f} s ({warm / baseline:.2f}x the baseline; target < 1 s: "
          f"{'met' if warm < 1 else 'NOT met'})")
    return 0 if warm < 1 else 1


if __name__ == "__main__":
    sys.exit(main())
