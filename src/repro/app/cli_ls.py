"""``repro ls`` (alias ``repro show``): a table of the runs and sweeps under one or more roots."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from statistics import mean
from typing import Any

from repro import paths
from repro.app.run_index import HEADLINE_METRICS, discover

__all__ = ["ls_main", "rows"]


def _verdict_counts(runs: list[dict]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for run in runs:
        for claim in run["measured"]:
            verdict = run["verdicts"].get(claim)
            counts[verdict] = counts.get(verdict, 0) + 1
    # the verdict words as the runs recorded them: most frequent first, then by name (a stable order)
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], str(kv[0]))))


def _row(item: dict[str, Any]) -> dict[str, Any]:
    if item["kind"] == "run":
        runs, status = [item], item["status"]
        metrics = {m: item["metrics"].get(m) for m, *_ in HEADLINE_METRICS}
    else:
        runs = item["jobs"]
        by_status: dict[str, int] = {}
        for job in runs:
            by_status[job["status"]] = by_status.get(job["status"], 0) + 1
        status = f"{len(runs)}/{item['n_planned']} jobs" + "".join(
            f", {n} {s}" for s, n in sorted(by_status.items()))
        done = [j for j in runs if j["complete"]]
        metrics = {m: (mean(vals) if (vals := [j["metrics"][m] for j in done if m in j["metrics"]]) else None)
                   for m, *_ in HEADLINE_METRICS}
    return {"kind": item["kind"], "name": item["name"], "tags": item["tags"], "date": item["date"],
            "experiment": item["experiment"], "status": status, "metrics": metrics,
            "verdicts": _verdict_counts(runs), "path": item["path"]}


def rows(roots: list[Path]) -> list[dict[str, Any]]:
    """One row per run or sweep under ``roots``, newest first (then by path: a stable order)."""
    found = [_row(item) for item in discover(roots)]
    found.sort(key=lambda r: r["path"])
    found.sort(key=lambda r: r["date"], reverse=True)
    return found


def _fmt(value: Any) -> str:
    return "-" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value)


def table(found: list[dict[str, Any]]) -> str:
    head = ["kind", "name", "date", "experiment", "status", *(m.short for m in HEADLINE_METRICS),
            "verdicts", "tags", "path"]
    body = [[r["kind"], r["name"], r["date"], r["experiment"] or "-", r["status"],
             *(_fmt(r["metrics"][m]) for m, *_ in HEADLINE_METRICS),
             ", ".join(f"{n} {v}" for v, n in r["verdicts"].items()) or "-",
             ",".join(r["tags"]) or "-", r["path"]] for r in found]
    widths = [max(len(str(c)) for c in col) for col in zip(head, *body)]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(line, widths)).rstrip() for line in [head, *body]]
    return "\n".join(lines) + "\nverdicts: counts of the measured claims' verdicts; a sweep's over its jobs, " \
                              "its metrics the mean over its finished jobs\n"


def ls_main(argv: list[str], *, prog: str = "repro ls") -> int:
    parser = argparse.ArgumentParser(
        prog=prog, description="A table of the runs and sweeps found under the run directories "
        f"({paths.OUTPUTS_DIR}/ and {paths.MULTIRUN_DIR}/ of the working directory, or --root): name, date, "
        "experiment, status, headline metrics, verdict counts, tags.")
    parser.add_argument("--root", action="append", metavar="DIR", help="search DIR instead (repeatable)")
    parser.add_argument("--tag", action="append", metavar="TAG", help="only runs and sweeps with this tag")
    parser.add_argument("--json", action="store_true", help="one JSON list instead of the table")
    ns = parser.parse_args(argv)
    roots = [Path(r) for r in ns.root] if ns.root else paths.run_roots()
    for root in ns.root or []:
        if not Path(root).is_dir():
            print(f"{prog}: error: {root}: no such directory (expected a directory holding run or sweep "
                  "directories)", file=sys.stderr)
            return 2
    found = rows(roots)
    if ns.tag:
        found = [r for r in found if set(ns.tag) <= set(r["tags"])]
    if ns.json:
        print(json.dumps(found, indent=1))
    elif not found:
        print(f"no runs or sweeps under {', '.join(map(str, roots))}")
    else:
        print(table(found), end="")
    return 0
