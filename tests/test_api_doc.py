"""docs/api.md runs as written: every ```python block, in order, in one namespace."""
from __future__ import annotations

import re

from conftest import ROOT

DOC = ROOT / "docs" / "api.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_every_python_block_of_the_api_page_runs(tmp_path, monkeypatch, capsys):
    blocks = _blocks()
    assert len(blocks) >= 4  # table, features, fit/predict, results
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name}[block {i}]", "exec"), namespace)
    out = capsys.readouterr().out
    assert "not fitted: NotFittedError" in out
    assert (tmp_path / "my_run" / "results.json").is_file()
    assert 0.0 <= namespace["accuracy"] <= 1.0
