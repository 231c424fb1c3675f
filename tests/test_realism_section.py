"""Realism evidence (realism.json) of data=realistic runs and the report section that reads it."""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import SMALL, compose
from repro.run.manifest import REALISM_FILE, REQUIRED_FILES
from repro.run.pipeline import run_pipeline
from repro.realism.statistics import STATISTICS
from repro.realism.evidence import realism_evidence
from repro.synth.generate import GeneratorConfig


def test_paper_tables_on_realistic_data_claims_no_calibration():
    cfg = compose("run", ["experiment=paper_tables", "data=realistic"])
    assert cfg.data.calibrated_claims == [] and cfg.data.realism_evidence
    from pathlib import Path

    import yaml

    preset = yaml.safe_load((Path(__file__).parents[1] / "conf" / "data" / "realistic.yaml").read_text())
    assert preset["synth"]["sensor"]["xy_noise_px"] != GeneratorConfig().sensor.xy_noise_px
    assert cfg.data.synth.sensor.xy_noise_px == preset["synth"]["sensor"]["xy_noise_px"]  # the preset, not paper_calibrated's
    assert compose("run", ["experiment=paper_tables", "data=paper_calibrated"]).data.calibrated_claims  # that preset is


@pytest.fixture(scope="module")
def realistic_run(tmp_path_factory):
    """A small data=realistic run without real hands fetched (REPRO_REAL_HANDS_DIR empty)."""
    mp = pytest.MonkeyPatch()
    empty = tmp_path_factory.mktemp("nohands")
    mp.setenv("REPRO_REAL_HANDS_DIR", str(empty))
    out = tmp_path_factory.mktemp("realistic")
    try:
        results = run_pipeline(compose("run", [*SMALL, "data=realistic", "notes.enabled=false"]), out)
    finally:
        mp.undo()
    return out, results


def test_realistic_run_saves_the_evidence_and_measured_classes(realistic_run):
    out, results = realistic_run
    assert REALISM_FILE not in REQUIRED_FILES and (out / REALISM_FILE).is_file()
    ev = json.loads((out / REALISM_FILE).read_text())
    assert set(ev["values"]) == {"uncalibrated", "calibrated"} and "make real-hands" in ev["real"]["missing"]
    # the calibrated set is the run's generator on the evidence seeds (pooled), the other the defaults
    from repro.realism.distance import pooled_statistics

    synth = compose("run", [*SMALL, "data=realistic", "notes.enabled=false"]).data.synth
    kw = dict(seeds=ev["seeds"], videos_per_gesture=ev["videos_per_gesture"], time_factors=ev["time_factors"])
    assert len(ev["seeds"]) > 1 and ev["seeds"][0] == ev["seed"]
    for name, cfg in (("calibrated", synth), ("uncalibrated", GeneratorConfig())):
        again = pooled_statistics(cfg, **kw)["bone_cv"]
        np.testing.assert_allclose(np.array(ev["values"][name]["bone_cv"], dtype=float), again, rtol=1e-12)
    assert results["realism"]["real_fetched"] is False and any("realism evidence" in w for w in results["warnings"])
    assert not any(c["class"] == "calibrated" for c in results["claims"])
    assert {c["class"] for c in results["claims"] if c["id"].startswith("table3_silhouette")} == {"conditioning"}  # Table III conditions the worlds: never counted


def test_synthetic_run_saves_no_evidence(tmp_path):
    run_pipeline(compose("run", [*SMALL, "notes.enabled=false", "baseline=none"]), tmp_path)
    assert not (tmp_path / REALISM_FILE).exists()


def _evidence(tmp_path, with_real: bool):
    real = None
    info = {"missing": "real hands not fetched (x): run `make real-hands`"}
    if with_real:
        rng = np.random.default_rng(0)
        real = {name: rng.uniform(0, 1, 30) for name in STATISTICS}
        info = {"clips": 30, "languages": 3, "path": "x", "noise_certified": True}
    ev = realism_evidence(GeneratorConfig(), real=real, real_info=info, videos_per_gesture=2)
    (tmp_path / REALISM_FILE).write_text(json.dumps(ev))
    return SimpleNamespace(path=tmp_path, realism=json.loads((tmp_path / REALISM_FILE).read_text()))


def _text(section) -> str:
    parts = [getattr(b, "text", "") for b in section.blocks]
    for b in section.blocks:
        if hasattr(b, "rows"):
            parts += [c.text for row in b.rows for c in row]
    return " ".join(parts)


@pytest.mark.parametrize("with_real", [True, False])
def test_section_reads_the_saved_evidence(tmp_path, with_real):
    from repro.app.report.section_realism import REALISM_TITLE, realism_section

    run = _evidence(tmp_path, with_real)
    section, figures = realism_section(run)
    assert section.title == REALISM_TITLE == "How real is the synthetic hand?"
    text = _text(section)
    ev = json.loads((tmp_path / REALISM_FILE).read_text())
    assert len(figures) == 1 and figures[0].png.startswith(b"\x89PNG")
    if with_real:
        w1 = ev["distances"]["calibrated"]["bone_cv"]["distance"]
        assert f"{w1:.3f}" in text and "not fetched" not in text
        table = next(b for b in section.blocks if hasattr(b, "rows"))
        nearer = table.columns.index("calibrated nearer?")
        shown = {row[0].text: row[nearer].text for row in table.rows}
        assert shown == {k: "yes" if v else "no" for k, v in ev["closer"].items()}
        assert set(shown) == set(STATISTICS)
    else:
        assert "not fetched" in text and ev["distances"] == {}
        table = next(b for b in section.blocks if hasattr(b, "rows"))
        distance_cols = [i for i, c in enumerate(table.columns) if c.startswith("d / KS")]
        assert len(distance_cols) == 2
        assert {row[i].text for row in table.rows for i in distance_cols} == {"-"}  # nothing measured


def test_section_without_evidence_says_so(tmp_path):
    from repro.app.report.section_realism import realism_section

    section, figures = realism_section(SimpleNamespace(path=tmp_path, realism=None))
    assert figures == [] and "saved no realism evidence" in _text(section)


def test_a_snapshot_report_keeps_the_realism_section(tmp_path):
    """The report reads realism.json through its Reader, so --snapshot copies it and the
    committed report of a data=realistic run still has the section."""
    from repro.app.report.load import load

    run = _evidence(tmp_path / "run", False) if (tmp_path / "run").mkdir() is None else None
    # the smallest results.json the report accepts (metrics, claims and classes are required)
    (tmp_path / "run" / "results.json").write_text(json.dumps({"metrics": {}, "claims": [], "classes": [],
                                                               "config": {}}))
    data, reader = load(tmp_path / "run")
    assert data.realism == run.realism and (tmp_path / "run" / REALISM_FILE) in reader.read
