"""Each cached stage's code version is the import graph of the function that computes it: an edit
anywhere in that graph changes the stage's key, an edit outside it does not, and the code a
stage runs lies inside it."""
from __future__ import annotations

import shutil
import sys
import threading
from pathlib import Path

import pytest

from repro import paths

from repro.store import cache_keys

from repro.run import stages
from repro.store.cache_keys import STAGES, code_version, stage_modules
from repro.store.import_graph import ImportGraph

from conftest import SMALL, compose

SRC = paths.package_dir()


def _record_stages(monkeypatch, run_compute: bool):
    """Replace ``cached_stage`` in every loaded module of the package (each imports it by name)
    with one that records each stage's compute function and, when ``run_compute``, the package
    files its computation executes (a stub result otherwise). Returns both records."""
    computes: dict[str, object] = {}
    executed: dict[str, set[str]] = {}
    real = stages.cached_stage

    def recording(cache, stage, *, compute, **kwargs):
        computes.setdefault(stage, compute)
        if not run_compute:
            return {"latency": {}, "available": True}
        files = executed.setdefault(stage, set())

        def profile(frame, event, arg):
            if event == "call":
                files.add(frame.f_code.co_filename)

        def traced():
            sys.setprofile(profile)
            threading.setprofile(profile)
            try:
                return compute()
            finally:
                sys.setprofile(None)
                threading.setprofile(None)

        return real(None, stage, compute=traced, **kwargs)

    for name, module in list(sys.modules.items()):
        if name.startswith("repro.") and name != "repro.run.stages" and getattr(module, "cached_stage", None) is real:
            monkeypatch.setattr(module, "cached_stage", recording)
    return computes, executed


@pytest.fixture(scope="module")
def small_run_stages(tmp_path_factory):
    """stage -> (compute function, package files executed) for the stages of one small run, and
    the compute functions of the robot stages (recorded, not simulated)."""
    import repro.app.robot_stage
    from repro.run.experiment import fit_experiment
    from repro.run.pipeline import run_pipeline

    with pytest.MonkeyPatch.context() as mp:
        computes, executed = _record_stages(mp, run_compute=True)
        run_pipeline(compose("run", SMALL), tmp_path_factory.mktemp("run"))
    cfg = compose("run", SMALL + ["robot.enabled=true"])
    exp = fit_experiment(cfg)
    with pytest.MonkeyPatch.context() as mp:
        robot_computes, _ = _record_stages(mp, run_compute=False)
        repro.app.robot_stage.robot_stage(exp, cfg)
    return {s: (c, executed[s]) for s, c in computes.items()}, robot_computes


@pytest.fixture(scope="module")
def stage_computes(small_run_stages):
    ran, robot = small_run_stages
    return {**{s: c for s, (c, _) in ran.items()}, **robot}


def test_every_cached_stage_is_seen_and_versioned_by_the_module_defining_its_computation(stage_computes):
    assert set(stage_computes) == set(STAGES) - {"run"}
    entries = {s: stage_modules(c) for s, c in stage_computes.items()}
    assert entries["data"] == ("repro.run.experiment",) and entries["evaluation"] == ("repro.evaluation.protocol",)
    assert entries["robot"] == entries["robot_filmstrips"] == ("repro.app.robot_stage",)


def _outside_version(graph: ImportGraph, compute, files: set[str]) -> set[str]:
    module_of = {path.resolve(): name for name, path in graph.files.items()}
    executed = {module_of[Path(f).resolve()] for f in files if Path(f).resolve() in module_of}
    assert set(stage_modules(compute)) < executed, executed  # the trace saw the stage run
    return executed - graph.reachable(stage_modules(compute))


def test_the_code_each_stage_runs_lies_inside_its_code_version(small_run_stages):
    """What a stage's computation executes (traced) must be code its key covers; a module it
    runs without importing (a source registered from outside, say) is named here."""
    ran, _ = small_run_stages
    graph = ImportGraph(SRC)
    for stage, (compute, files) in ran.items():
        outside = _outside_version(graph, compute, files)
        assert not outside, f"stage {stage} runs {sorted(outside)}, which its code version does not cover"


@pytest.mark.slow
def test_the_robot_stages_run_code_inside_their_version(tmp_path):
    """The robot stages simulated and rendered for real (4 episodes, one filmstrip), traced."""
    import repro.app.robot_stage
    from repro.run.experiment import fit_experiment
    from test_robot_stage import TINY_ROBOT_RUN

    cfg = compose("run", TINY_ROBOT_RUN)
    exp = fit_experiment(cfg)
    with pytest.MonkeyPatch.context() as mp:
        computes, executed = _record_stages(mp, run_compute=True)
        repro.app.robot_stage.robot_stage(exp, cfg)
    assert set(computes) == {"robot", "robot_filmstrips"}
    graph = ImportGraph(SRC)
    for stage, compute in computes.items():
        outside = _outside_version(graph, compute, executed[stage])
        assert not outside, f"stage {stage} runs {sorted(outside)}, which its code version does not cover"


# --------------------------------------------------------------------------- edits in a copy of the package


@pytest.fixture
def package_copy(tmp_path) -> Path:
    root = tmp_path / "src" / "repro"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _versions(root: Path, stage_computes) -> dict[str, str]:
    graph = ImportGraph(root)
    out = {s: code_version(stage_modules(c, graph), graph) for s, c in stage_computes.items()}
    out["run"] = code_version(None, graph)
    return out


def _edit(root: Path, rel: str, text: str = "\n# an edit\n") -> None:
    path = root / rel
    path.write_text(path.read_text() + text)


CASES = [  # stage, a file it reaches only through imports (shown: the import chain)
    ("data", "synth/sensor.py"),  # experiment -> data.load -> synth.generate -> synth.sensor
    ("features", "data/schema.py"),  # experiment -> data.table -> data.schema
    ("model", "model/em.py"),  # experiment -> model.classifier -> model.em
    ("evaluation", "evaluation/variance_axes.py"),  # evaluation -> variance_axes (the stale hit of issue 21)
    ("notes", "model/voting.py"),  # pipeline -> notes -> model.voting
    ("outputs", "store/atomic.py"),  # outputs -> manifest -> atomic
    ("robot", "robot/servo.py"),  # robot_stage -(in a function)-> latency -> tasks -> servo
    ("robot_filmstrips", "robot/frames.py"),  # robot_stage -(in a function)-> frames
    ("run", "app/report/build.py"),  # the whole package
]


@pytest.mark.parametrize("stage,rel", CASES, ids=[s for s, _ in CASES])
def test_editing_a_file_a_stage_reaches_changes_its_key(package_copy, stage_computes, stage, rel):
    module = "repro." + rel.removesuffix(".py").replace("/", ".")
    if stage != "run":
        assert module not in stage_modules(stage_computes[stage])  # reached through the graph
    before = _versions(package_copy, stage_computes)
    _edit(package_copy, rel)
    after = _versions(package_copy, stage_computes)
    assert after[stage] != before[stage]


def test_editing_the_report_leaves_every_computed_stage_alone(package_copy, stage_computes):
    before = _versions(package_copy, stage_computes)
    _edit(package_copy, "app/report/build.py")
    _edit(package_copy, "app/report/section_tables.py")
    after = _versions(package_copy, stage_computes)
    assert {s for s in STAGES if after[s] != before[s]} == {"run"}
    assert after["data"] == before["data"]


def test_a_function_local_import_is_followed(package_copy, stage_computes):
    """A new module imported only inside a function of the evaluation is part of its version."""
    (package_copy / "extra_step.py").write_text("FACTOR = 1.0\n")
    _edit(package_copy, "evaluation/protocol.py", "\n\ndef _later():\n    from repro import extra_step\n\n"
                                         "    return extra_step.FACTOR\n")
    before = _versions(package_copy, stage_computes)
    _edit(package_copy, "extra_step.py", "FACTOR = 0.5\n")
    after = _versions(package_copy, stage_computes)
    assert after["evaluation"] != before["evaluation"]
    assert after["data"] == before["data"]  # the data stage does not reach the evaluation


def test_a_compute_function_outside_the_package_is_refused():
    with pytest.raises(ValueError, match="outside"):
        stage_modules(lambda: 0)


def test_versions_are_computed_once_per_process(monkeypatch):
    calls = []
    graph = cache_keys._package_graph()
    real = graph.reachable
    monkeypatch.setattr(graph, "reachable", lambda modules: calls.append(1) or real(modules))
    monkeypatch.setattr(cache_keys, "_code_versions", {})
    first = code_version(("repro.features",))
    assert code_version(["repro.features"]) == first and len(calls) == 1
    assert code_version(("repro.evaluation.metrics",)) != first and len(calls) == 2
