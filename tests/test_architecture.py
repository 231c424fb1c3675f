"""The package's architecture, held by tests instead of discipline: the core imports no shell
dependency, and no two modules import each other (directly or around a loop)."""
from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import repro
from repro.store.import_graph import ImportGraph

SRC = Path(repro.__file__).resolve().parent
SHELLS = ("repro.app",)
"""The application layer (commands, tracking, sweeps, calibration, reports) is the ``repro.app``
subpackage."""
STAGES = ("repro.robot", "repro.video")
"""Optional stages that need heavy libraries (robosuite/MuJoCo, OpenCV/MediaPipe): packages of
their own that the shell hands to the core (repro.run.extensions); the core never imports them and
they never import the shell. Everything else is the core, usable from a notebook without a config
framework."""
HEAVY = ("hydra", "omegaconf", "mlflow", "robosuite", "mujoco", "cv2", "jinja2", "matplotlib")
PIPELINE_PACKAGES = ("data", "synth", "features", "model", "evaluation", "claims", "multiverse", "run", "store",
                     "config", "realism")
"""The core's subpackages and modules in the order of the pipeline (README's layout section)."""

MODULES = sorted(m.name for m in pkgutil.walk_packages(repro.__path__, "repro."))
CORE = [m for m in MODULES if not m.startswith(SHELLS + STAGES)]


def _loaded_heavy(modules: list[str]) -> list[str]:
    code = ("import sys\n" + "".join(f"import {m}\n" for m in modules)
            + f"print(' '.join(sorted({{k.split('.')[0] for k in sys.modules}} & set({HEAVY!r}))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.split()


def test_the_layout_is_the_documented_map():
    top = {m.split(".")[1] for m in MODULES}
    assert not top & {"cli", "sweep", "jobs", "tracking", "calibrate", "report"}  # the shell is repro.app
    assert {"app", "robot", "video", *PIPELINE_PACKAGES} <= top
    assert "repro.app.cli" in MODULES and "repro.config.video" in CORE and "repro.robot.tasks" not in CORE
    # no flat prefix families left in the core's top level (cache_*, realism_*, ...)
    flat = [m for m in CORE if m.count(".") == 1 and m.split(".")[1] not in PIPELINE_PACKAGES]
    assert sorted(flat) == ["repro.bounds", "repro.errors", "repro.feature_options", "repro.paths", "repro.progress"]
    readme = (SRC.parents[1] / "README.md").read_text()
    assert all(f"`{p}/`" in readme or f"`{p}.py`" in readme for p in PIPELINE_PACKAGES + ("app", "robot", "video"))


def test_core_modules_load_no_shell_dependency():
    assert len(CORE) > 20 and "repro.run.pipeline" in CORE and "repro.model.em" in CORE
    heavy = _loaded_heavy(CORE)
    if heavy:  # name the module that pulls them in
        culprits = {m: _loaded_heavy([m]) for m in CORE}
        raise AssertionError(f"core modules load {heavy}: " + ", ".join(
            f"{m} -> {h}" for m, h in culprits.items() if h))


def import_graph() -> dict[str, set[str]]:
    """repro module -> the repro modules it imports anywhere in its source (lazy imports too),
    from the one parser of the package's imports (the stage cache's code versions use it too)."""
    return {m: set(deps) for m, deps in ImportGraph(SRC, exact=True).graph().items()}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert find_cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles():
    graph = import_graph()
    assert graph["repro.run.pipeline"] >= {"repro.run.experiment", "repro.evaluation.protocol"}
    assert find_cycles(graph) == []


def test_no_core_module_imports_the_shell():
    # lazy imports included: the shell hands its sources and stages in (repro.run.extensions)
    graph = import_graph()
    assert graph["repro.app.cli"] and any(d.startswith(SHELLS) for d in graph["repro.app.jobs"])  # the graph sees the shell
    used = {m: sorted(d for d in deps if d.startswith(SHELLS + STAGES)) for m, deps in graph.items() if m in CORE}
    assert {m: d for m, d in used.items() if d} == {}
    # the optional stages may use the core, never the shell
    staged = {m: sorted(d for d in deps if d.startswith(SHELLS)) for m, deps in graph.items() if m.startswith(STAGES)}
    assert {m: d for m, d in staged.items() if d} == {}


if __name__ == "__main__":  # python tests/test_architecture.py: print the cycles
    for cycle in find_cycles(import_graph()):
        print(" <-> ".join(cycle))
