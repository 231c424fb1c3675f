"""Every benchmark script still imports against the current package (a moved or renamed module
breaks a benchmark silently otherwise: nothing else imports them). Importing runs no benchmark:
each script measures only under ``if __name__ == "__main__"``."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("[a-z]*.py"))


def test_there_are_benchmarks():
    assert {p.stem for p in BENCHMARKS} >= {"resume", "tracking", "reproduction", "config_speed", "recognition"}


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.stem)
def test_benchmark_imports(path, monkeypatch):
    monkeypatch.syspath_prepend(str(path.parent))  # the scripts import their shared helper by name
    spec = importlib.util.spec_from_file_location(f"benchmark_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)
    spec.loader.exec_module(module)  # raises on an import that no longer resolves
