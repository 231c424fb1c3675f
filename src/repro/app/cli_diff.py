"""``repro diff A B``: what differs between two runs, or two sweeps, of ``repro run``.

Config keys that differ (from each run's recorded config), metrics that changed with the
absolute and relative change, and claims whose verdict changed. Two sweeps: their configs, each
pair of jobs matched by the overrides that tell a sweep's jobs apart, and the mean of each metric
over the finished jobs. Wall-clock metrics (:data:`repro.run.experiment.TIMING_METRICS`) differ on
every run and are left out unless ``--all``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from statistics import mean
from typing import Any

from repro.app.report.kind import is_sweep_dir
from repro.app.run_index import is_run_dir, read_run, read_sweep, varying_overrides
from repro.run.file_names import JOB_FILE, RESULTS_FILE

__all__ = ["REL_TOL", "ABS_TOL", "diff_runs", "diff_sweeps", "diff_main"]

REL_TOL = 1e-9
ABS_TOL = 1e-12
"""Two metric values are equal within these tolerances (floats agree to about 1e-14 across
machines when the decisions agree; anything larger is a change worth showing)."""


def _timing_metrics() -> tuple[str, ...]:
    from repro.run.experiment import TIMING_METRICS  # the one list; importing it loads the core (~1 s)

    return TIMING_METRICS


def config_diff(a: dict[str, Any], b: dict[str, Any]) -> list[dict[str, Any]]:
    """Keys whose values differ (a key only one side has: the other's value is ``None``, ``missing``)."""
    out = []
    for key in sorted(set(a) | set(b)):
        if a.get(key, _MISSING) != b.get(key, _MISSING):
            out.append({"key": key, "a": a.get(key), "b": b.get(key),
                        "missing": "a" if key not in a else "b" if key not in b else None})
    return out


_MISSING = object()


def metric_diff(a: dict[str, float], b: dict[str, float], *, skip: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Metrics that changed beyond :data:`REL_TOL` / :data:`ABS_TOL`: values, change b - a, relative change."""
    out = []
    for name in sorted((set(a) | set(b)) - set(skip)):
        va, vb = a.get(name), b.get(name)
        if va is not None and vb is not None and math.isclose(va, vb, rel_tol=REL_TOL, abs_tol=ABS_TOL):
            continue
        change = None if va is None or vb is None else vb - va
        relative = None if change is None or va == 0 else change / abs(va)
        out.append({"metric": name, "a": va, "b": vb, "change": change, "relative": relative})
    return out


def verdict_diff(a: dict[str, str], b: dict[str, str]) -> list[dict[str, Any]]:
    return [{"claim": c, "a": a.get(c), "b": b.get(c)} for c in sorted(set(a) | set(b)) if a.get(c) != b.get(c)]


def diff_runs(a: dict, b: dict, *, include_timing: bool = False) -> dict[str, Any]:
    """The differences of two :func:`repro.app.run_index.read_run` records."""
    skip = () if include_timing else _timing_metrics()
    return {"kind": "run", "a": a["path"], "b": b["path"], "name_a": a["name"], "name_b": b["name"],
            "config": config_diff(a["config"], b["config"]),
            "metrics": metric_diff(a["metrics"], b["metrics"], skip=skip),
            "verdicts": verdict_diff(a["verdicts"], b["verdicts"])}


def _mean_metrics(jobs: list[dict]) -> dict[str, float]:
    done = [j for j in jobs if j["complete"]]
    names = set().union(*(j["metrics"] for j in done)) if done else set()
    return {m: mean(vals) for m in sorted(names) if (vals := [j["metrics"][m] for j in done if m in j["metrics"]])}


def diff_sweeps(a: dict, b: dict, *, include_timing: bool = False) -> dict[str, Any]:
    """Two :func:`repro.app.run_index.read_sweep` records: config, jobs paired by their varying
    overrides (unpaired jobs listed), and the mean of each metric over each sweep's finished jobs."""
    keys_a, keys_b = varying_overrides(a["jobs"]), varying_overrides(b["jobs"])
    by_b = {}
    for key, job in zip(keys_b, b["jobs"]):
        by_b.setdefault(key, job)
    pairs, unpaired_a = [], []
    paired_b = set()
    for key, job in zip(keys_a, a["jobs"]):
        other = by_b.get(key)
        if other is None or other["path"] in paired_b:
            unpaired_a.append(job["path"])
            continue
        paired_b.add(other["path"])
        pairs.append({"overrides": list(key), **diff_runs(job, other, include_timing=include_timing)})
    skip = () if include_timing else _timing_metrics()
    return {"kind": "sweep", "a": a["path"], "b": b["path"], "name_a": a["name"], "name_b": b["name"],
            "config": config_diff(a["config"], b["config"]),
            "overrides": {"a": a["overrides"], "b": b["overrides"]},
            "jobs": pairs, "unpaired_a": unpaired_a,
            "unpaired_b": [j["path"] for j in b["jobs"] if j["path"] not in paired_b],
            "aggregate": metric_diff(_mean_metrics(a["jobs"]), _mean_metrics(b["jobs"]), skip=skip)}


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.6g}"
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)


def _table(head: list[str], body: list[list[Any]], indent: str = "  ") -> list[str]:
    cells = [head, *[[_fmt(c) for c in row] for row in body]]
    widths = [max(len(str(r[i])) for r in cells) for i in range(len(head))]
    return [indent + "  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in cells]


def _sections(d: dict[str, Any], indent: str = "") -> list[str]:
    lines = [f"{indent}config: {len(d['config'])} key(s) differ"]
    if d["config"]:
        lines += _table(["key", "A", "B"], [[c["key"], "(absent)" if c["missing"] == "a" else c["a"],
                                             "(absent)" if c["missing"] == "b" else c["b"]] for c in d["config"]],
                        indent + "  ")
    lines.append(f"{indent}metrics: {len(d['metrics'])} changed")
    if d["metrics"]:
        lines += _metric_table(d["metrics"], indent + "  ")
    lines.append(f"{indent}verdicts: {len(d['verdicts'])} changed")
    if d["verdicts"]:
        lines += _table(["claim", "A", "B"], [[v["claim"], v["a"], v["b"]] for v in d["verdicts"]], indent + "  ")
    return lines


def _metric_table(rows: list[dict], indent: str) -> list[str]:
    return _table(["metric", "A", "B", "change", "relative"],
                  [[m["metric"], m["a"], m["b"], None if m["change"] is None else f"{m['change']:+.6g}",
                    None if m["relative"] is None else f"{m['relative']:+.1%}"] for m in rows], indent)


def render(d: dict[str, Any]) -> str:
    lines = [f"A: {d['a']} ({d['name_a']})", f"B: {d['b']} ({d['name_b']})"]
    if d["kind"] == "run":
        return "\n".join(lines + _sections(d)) + "\n"
    lines.append(f"sweep config: {len(d['config'])} key(s) differ")
    if d["config"]:
        lines += _table(["key", "A", "B"], [[c["key"], c["a"], c["b"]] for c in d["config"]])
    lines.append(f"jobs: {len(d['jobs'])} paired by their overrides, {len(d['unpaired_a'])} only in A, "
                 f"{len(d['unpaired_b'])} only in B")
    for pair in d["jobs"]:
        lines.append(f"  {Path(pair['a']).name} <-> {Path(pair['b']).name} [{' '.join(pair['overrides']) or 'all'}]")
        lines += _sections(pair, indent="    ")
    for side in ("a", "b"):
        for path in d[f"unpaired_{side}"]:
            lines.append(f"  only in {side.upper()}: {path}")
    lines.append(f"aggregate (mean over finished jobs): {len(d['aggregate'])} metric(s) changed")
    if d["aggregate"]:
        lines += _metric_table(d["aggregate"], "  ")
    return "\n".join(lines) + "\n"


def _kind(path: Path) -> str:
    """``run`` or ``sweep``; a one-line refusal (ValueError) for anything else."""
    if not path.is_dir():
        raise ValueError(f"{path}: no such directory (expected a run or sweep directory of `repro run`)")
    if is_sweep_dir(path):
        return "sweep"
    if (path / RESULTS_FILE).is_file():
        return "run"
    if is_run_dir(path):
        raise ValueError(f"{path}: no {RESULTS_FILE}: the run did not complete (see its {JOB_FILE})")
    raise ValueError(f"{path}: neither a run directory (holds {RESULTS_FILE}) nor a sweep directory of `repro run -m`")


def diff_main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="repro diff", description="Differing config keys, changed metrics (absolute and relative) "
        "and changed verdicts of two run directories, or two sweep directories (jobs paired by overrides).")
    parser.add_argument("a", metavar="A", help="run or sweep directory")
    parser.add_argument("b", metavar="B", help="run or sweep directory (the same kind as A)")
    parser.add_argument("--json", action="store_true", help="the differences as JSON")
    parser.add_argument("--all", action="store_true", help="include the wall-clock metrics")
    ns = parser.parse_args(argv)
    a, b = Path(ns.a), Path(ns.b)
    try:
        kinds = (_kind(a), _kind(b))
    except ValueError as exc:
        print(f"repro diff: error: {exc}", file=sys.stderr)
        return 2
    if kinds[0] != kinds[1]:
        print(f"repro diff: error: {a} is a {kinds[0]} directory, {b} a {kinds[1]} directory; "
              "expected two runs or two sweeps", file=sys.stderr)
        return 2
    if kinds[0] == "run":
        d = diff_runs(read_run(a), read_run(b), include_timing=ns.all)
    else:
        d = diff_sweeps(read_sweep(a), read_sweep(b), include_timing=ns.all)
    print(json.dumps(d, indent=1, default=str) if ns.json else render(d), end="\n" if ns.json else "")
    return 0
