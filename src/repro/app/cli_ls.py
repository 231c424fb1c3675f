"""``repro ls`` (alias ``repro show``): a table of the runs and sweeps under one or more roots, and
(``--uri``) of an MLflow store: the run directories are the record, the store a copy of them, so a
directory found both ways is one row (with its MLflow run id); the store adds the runs whose
directories are elsewhere."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from statistics import mean
from typing import Any

from repro import paths
from repro.app.run_index import HEADLINE_METRICS, discover, verdict_counts

__all__ = ["ls_main", "merge", "mlflow_rows", "rows"]


def _verdict_counts(runs: list[dict]) -> dict[str, int]:
    return verdict_counts(run["verdicts"].get(claim) for run in runs for claim in run["measured"])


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


def _mlflow_runs(uri: str) -> list[Any]:
    """Every run of every experiment of the store (active ones), page by page."""
    from repro.app.mlflow_store import get_client

    client = get_client(uri)
    names = {e.experiment_id: e.name for e in client.search_experiments()}
    ids = list(names)
    runs, token = [], None
    while ids:
        page = client.search_runs(ids, max_results=1000, page_token=token)
        runs += list(page)
        token = page.token
        if not token:
            break
    for run in runs:
        run.experiment_name = names.get(run.info.experiment_id)
    return runs


def _mlflow_row(run, children: list) -> dict[str, Any]:
    import time

    tags = run.data.tags
    sweep = tags.get("repro.role") == "sweep"
    members = children if sweep else [run]

    def words(r) -> list[str]:  # the run's repro.verdicts tag {verdict: count} as verdict words
        try:
            counts = json.loads(r.data.tags.get("repro.verdicts") or "{}")
        except ValueError:
            return []
        return [v for v, n in counts.items() for _ in range(int(n))]

    verdicts = verdict_counts(w for member in members for w in words(member))
    finished = [m for m in members if m.data.tags.get("repro.status") in ("ok", "skipped")]
    metrics = {m: (mean(vals) if (vals := [r.data.metrics[m] for r in finished if m in r.data.metrics]) else None)
               for m, *_ in HEADLINE_METRICS}
    if sweep:
        from repro.app.sweep_summary import JOB_STATUSES

        outcome = run.data.metrics  # the sweep's counts, logged on its parent run at its end
        if "n_jobs" in outcome:
            status = f"{int(outcome['n_jobs'])} jobs" + "".join(
                f", {int(n)} {word}" for word in JOB_STATUSES if (n := outcome.get("n_" + word.replace(" ", "_"))))
        else:  # not ended (or killed before it could say): what its jobs' runs say
            by_status: dict[str, int] = {}
            for child in children:
                st = child.data.tags.get("repro.status") or child.info.status
                by_status[st] = by_status.get(st, 0) + 1
            status = f"{run.info.status.lower()}, {len(children)} job runs" + "".join(
                f", {n} {st}" for st, n in sorted(by_status.items()))
        experiment = next((c.data.tags["repro.run.experiment"] for c in children if c.data.tags.get("repro.run.experiment")), None)
    else:
        status = tags.get("repro.status") or run.info.status.lower()
        experiment = tags.get("repro.run.experiment") or None
    user_tags = [t for t in (tags.get("repro.tags") or "").split(",") if t]
    started = run.info.start_time
    where = tags.get("repro.sweep_dir" if sweep else "repro.run_dir")
    # unnamed: the directory's name, as for a directory's row (the MLflow run name is a long label)
    name = tags.get("repro.name") or (Path(where).name if where else run.info.run_name)
    return {"kind": "sweep" if sweep else "run", "name": name,
            "tags": user_tags,
            "date": time.strftime("%Y-%m-%d %H:%M", time.localtime(started / 1000)) if started else "",
            "experiment": experiment, "status": status, "metrics": metrics, "verdicts": verdicts,
            "path": where or f"runs:/{run.info.run_id}",
            "mlflow_run_id": run.info.run_id, "mlflow_experiment": run.experiment_name}


def mlflow_rows(uri: str) -> list[dict[str, Any]]:
    """One row per top-level run of the MLflow store at ``uri``: a sweep's parent run (its jobs'
    runs counted in it) or a single run; the same columns as :func:`rows`."""
    runs = _mlflow_runs(uri)
    children: dict[str, list] = {}
    for run in runs:
        parent = run.data.tags.get("mlflow.parentRunId")
        if parent:
            children.setdefault(parent, []).append(run)
    found = [_mlflow_row(run, children.get(run.info.run_id, [])) for run in runs
             if not run.data.tags.get("mlflow.parentRunId")]
    return _newest_first(found)


def _newest_first(found: list[dict[str, Any]]) -> list[dict[str, Any]]:
    found.sort(key=lambda r: r["path"])
    found.sort(key=lambda r: r["date"], reverse=True)
    return found


def merge(dirs: list[dict[str, Any]], tracked: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Directory rows (the record) with the MLflow run id of the same directory added, and the
    store's rows of directories not found here (e.g. on a cluster's file system)."""
    out = [dict(r, mlflow_run_id=None) for r in dirs]
    by_path = {str(Path(r["path"]).resolve()): r for r in out}
    for row in tracked:
        here = None if row["path"].startswith("runs:/") else by_path.get(str(Path(row["path"]).resolve()))
        if here is not None:
            here["mlflow_run_id"] = row["mlflow_run_id"]
        else:
            out.append(row)
    return _newest_first(out)


def rows(roots: list[Path]) -> list[dict[str, Any]]:
    """One row per run or sweep under ``roots``, newest first (then by path: a stable order)."""
    return _newest_first([_row(item) for item in discover(roots)])


def _fmt(value: Any) -> str:
    return "-" if value is None else f"{value:.3f}" if isinstance(value, float) else str(value)


def table(found: list[dict[str, Any]], *, mlflow: bool = False) -> str:
    head = ["kind", "name", "date", "experiment", "status", *(m.short for m in HEADLINE_METRICS),
            "verdicts", "tags", *(["mlflow run"] if mlflow else []), "path"]
    body = [[r["kind"], r["name"], r["date"], r["experiment"] or "-", r["status"],
             *(_fmt(r["metrics"][m]) for m, *_ in HEADLINE_METRICS),
             ", ".join(f"{n} {v}" for v, n in r["verdicts"].items()) or "-",
             ",".join(r["tags"]) or "-", *([(r.get("mlflow_run_id") or "-")[:12]] if mlflow else []), r["path"]]
            for r in found]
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
    parser.add_argument("--uri", metavar="URI", help="also list the runs of this MLflow store (a sweep: its parent "
                        "run); a run whose directory is listed too gets its MLflow run id")
    parser.add_argument("--json", action="store_true", help="one JSON list instead of the table")
    ns = parser.parse_args(argv)
    roots = [Path(r) for r in ns.root] if ns.root else paths.run_roots()
    for root in ns.root or []:
        if not Path(root).is_dir():
            print(f"{prog}: error: {root}: no such directory (expected a directory holding run or sweep "
                  "directories)", file=sys.stderr)
            return 2
    found = rows(roots)
    if ns.uri:
        from repro.app.mlflow_store import sqlite_path
        from repro.errors import ReproError

        db = sqlite_path(ns.uri)
        if db is not None and not db.is_file():  # listing never creates a store
            print(f"{prog}: error: --uri {ns.uri}: {db}: no such file (expected an MLflow SQLite store)",
                  file=sys.stderr)
            return 2

        try:
            tracked = mlflow_rows(ns.uri)
        except ReproError as exc:
            print(f"{prog}: error: --uri {ns.uri}: {exc}", file=sys.stderr)
            return 2
        except Exception as exc:  # the store cannot be opened or searched: one line, no traceback
            print(f"{prog}: error: --uri {ns.uri}: cannot read the MLflow store ({type(exc).__name__}: "
                  f"{str(exc).splitlines()[0] if str(exc) else ''})", file=sys.stderr)
            return 2
        found = merge(found, tracked)
    if ns.tag:
        found = [r for r in found if set(ns.tag) <= set(r["tags"])]
    if ns.json:
        print(json.dumps(found, indent=1))
    elif not found:
        print(f"no runs or sweeps under {', '.join(map(str, roots))}" + (f" or in {ns.uri}" if ns.uri else ""))
    else:
        print(table(found, mlflow=bool(ns.uri)), end="")
    return 0
