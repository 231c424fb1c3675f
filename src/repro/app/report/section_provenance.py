"""Report section 5, provenance: code, data, config, tracking and how to rerun."""
from __future__ import annotations

import os
import shlex
from pathlib import Path

from repro.app.report.cells import SECTION_TITLES
from repro.app.report.document import Cell, Code, Paragraph, Section, Table
from repro.app.report.load import RunData, SweepData


def _rel(path: Path, out_dir: Path) -> str:
    return os.path.relpath(path.resolve(), out_dir.resolve())


def _rerun_commands(overrides: list[str], git: dict, multirun: bool) -> str:
    """Shell lines that re-run the experiment into a fixed directory and report on it."""
    lines = []
    if git.get("commit"):
        lines.append(f"git checkout {git['commit']}")
        if git.get("dirty"):
            lines.append("# the run had uncommitted changes: " + ", ".join(git.get("dirty_files") or []))
    lines.append("make venv")
    target = "multirun/rerun" if multirun else "outputs/rerun"
    where = f"hydra.sweep.dir={target}" if multirun else f"hydra.run.dir={target}"
    lines.append(shlex.join([".venv/bin/repro", "run", *(["-m"] if multirun else []), *overrides, where]))
    lines.append(shlex.join([".venv/bin/repro", "report", target]))
    return "\n".join(lines)


def _yaml(obj) -> str:
    import yaml

    return yaml.safe_dump(obj, sort_keys=False, default_flow_style=False, allow_unicode=True)


def _provenance_rows(run: RunData, out_dir: Path) -> list[list]:
    r = run.results
    prov = r.get("provenance") or {}
    git = prov.get("git") or {}
    cfg = r.get("config") or {}
    rows = [
        ["run directory", Cell(_rel(run.path, out_dir), code=True)],
        ["git commit", Cell(git.get("commit") or f"unknown ({git.get('reason') or 'not recorded by this run'})", code=True)],
        ["git branch", git.get("branch") or "-"],
        ["uncommitted changes", ("yes: " + ", ".join(git.get("dirty_files") or [])) if git.get("dirty")
         else ("no" if git.get("dirty") is False else "unknown")],
        ["command line", Cell(prov.get("command") or "not recorded (run from Python, not the repro command)", code=True)],
        [f"overrides (from {run.overrides_source})", Cell(" ".join(run.overrides) or "(none: defaults)", code=True)],
        ["dataset sha256", Cell(r.get("dataset_sha256") or "-", code=True)],
        ["seeds", Cell(", ".join(f"{k}={v}" for k, v in (("seed", cfg.get("seed")),
                                                           # runs recorded before model.random_state: model.seed
                                                           ("model.seed", (cfg.get("model") or {}).get("seed")),
                                                           ("model.random_state", (cfg.get("model") or {}).get("random_state")),
                                                           ("baseline.seed", (cfg.get("baseline") or {}).get("seed")))
                                 if v is not None), code=True)],
        ["experiment", str(cfg.get("experiment") or "-")],
    ]
    machine = prov.get("machine") or {}
    if machine:
        mem = machine.get("memory_bytes")
        rows.append(["machine", f"{machine.get('platform')}; {machine.get('cpu')} x {machine.get('cpu_count')}; "
                                f"{mem / 2**30:.1f} GiB" if mem else f"{machine.get('platform')}"])
    versions = r.get("versions") or {}
    rows.append(["package versions", Cell(", ".join(f"{k} {v}" for k, v in versions.items()), code=True)])
    timings = r.get("timings") or {}
    rows.append(["stage times (s)", ", ".join(f"{k} {v}" for k, v in timings.items())])
    if r.get("warnings"):
        rows.append(["data warnings", "; ".join(r["warnings"])])
    return rows


def mlflow_ui_command(tracking_uri: str) -> str:
    """How to browse a tracking store: ``mlflow ui`` for a SQLite store, the server's address
    otherwise."""
    if tracking_uri.startswith(("http://", "https://")):
        return f"open {tracking_uri} (a running `mlflow server`)"
    return shlex.join(["mlflow", "ui", "--backend-store-uri", tracking_uri])


def _tracking_rows(mlflow: dict | None, what: str = "run") -> list[list]:
    if not mlflow:
        return [["MLflow", "none recorded in this run directory (tracking disabled, or the run predates it)"]]
    rows = [[f"MLflow {what} id", Cell(mlflow["run_id"], code=True)]]
    if mlflow.get("run_name"):
        rows.append([f"MLflow {what} name", Cell(mlflow["run_name"], code=True)])
    if mlflow.get("tracking_uri"):
        rows.append(["MLflow store", Cell(mlflow["tracking_uri"], code=True)])
        rows.append(["browse it", Cell(mlflow_ui_command(mlflow["tracking_uri"]), code=True)])
        if mlflow.get("experiment_id"):
            rows.append([f"MLflow {what} page", Cell(f"#/experiments/{mlflow['experiment_id']}/runs/{mlflow['run_id']}"
                                                     " (append to the UI's address)", code=True)])
    return rows


def provenance_run(run: RunData, out_dir: Path) -> Section:
    s = Section("provenance", SECTION_TITLES["provenance"])
    rows = _provenance_rows(run, out_dir) + _tracking_rows(run.mlflow)
    s.add(Table(["what", "value"], rows))
    git = (run.results.get("provenance") or {}).get("git") or {}
    s.add(Paragraph("To re-run this experiment and rebuild this report:"),
          Code(_rerun_commands(run.overrides, git, False), "sh"))
    s.add(Code(_yaml(run.config), "yaml", collapsed=True, summary="resolved config (config.yaml)"))
    return s


def provenance_sweep(sweep: SweepData, rep: RunData | None, out_dir: Path) -> Section:
    s = Section("provenance", SECTION_TITLES["provenance"])
    rows = [["sweep directory", Cell(_rel(sweep.path, out_dir), code=True)],
            ["sweep overrides (multirun.yaml)", Cell(" ".join(sweep.sweep_overrides) or "not recorded", code=True)],
            ["jobs", f"{len(sweep.jobs)} ({len(sweep.completed)} completed)"],
            ["summary.csv / aggregate.csv", f"{'present' if sweep.summary is not None else 'absent'} / "
                                            f"{'present' if sweep.aggregate is not None else 'absent'}"]]
    rows += _tracking_rows(sweep.mlflow, "parent run") if sweep.mlflow else []
    s.add(Table(["what", "value"], rows))
    if rep is not None:
        s.add(Paragraph(f"Representative job {rep.name}:"))
        s.add(Table(["what", "value"], _provenance_rows(rep, out_dir) + _tracking_rows(rep.mlflow)))
        git = (rep.results.get("provenance") or {}).get("git") or {}
        overrides = sweep.sweep_overrides or rep.overrides
        s.add(Paragraph("To re-run the sweep and rebuild this report:"),
              Code(_rerun_commands(overrides, git, bool(sweep.sweep_overrides)), "sh"))
        s.add(Code(_yaml(rep.config), "yaml", collapsed=True, summary=f"resolved config of job {rep.name}"))
    return s
