"""``repro report``: a run or sweep directory -> ``index.html`` + ``report.md`` + ``figures/``.

The content is built once as a :mod:`~repro.app.report.document` (sections of tables, paragraphs,
figures) and rendered by two jinja2 templates. Every number comes from the run's files; the
sentences of the reviewer notes are chosen from those numbers (e.g. "the same prediction for
208 of 208 clips"), not written by hand. Two builds of the same inputs give the same bytes
except for the build timestamp (``SOURCE_DATE_EPOCH`` pins it).

First the verdicts at a glance (above the table of contents), then the sections, in order: Summary,
The paper's tables, Figures, Robot execution, Reviewer notes, Provenance.
A ``repro robot -m`` noise sweep (``noise_curve.json``) gets the robot noise section alone.
"""
from __future__ import annotations

import base64
import datetime as _dt
import gzip
import io
import json
import logging
import os
import shutil
from pathlib import Path

from repro import __version__
from repro.run.manifest import RESULTS_FILE
from repro.app.report.cells import SECTION_TITLES
from repro.app.report.document import FigureBlock, Paragraph, Section
from repro.store.atomic import write_bytes_atomic
from repro.errors import ReproError, io_operation
from repro.app.report.load import Reader, ReportInputError, RobotSweepData, RunData, load, snapshot_name
from repro.app.report.first_screen import (counts_text, first_screen, rows_from_claims, rows_from_groups,
                                             rows_from_multiverse)
from repro.app.report.section_claims import interpretations_section, lead_text
from repro.app.report.section_notes import notes_section, sweep_notes_table
from repro.app.report.section_robot import noise_section, robot_figures, robot_section
from repro.app.report.section_provenance import provenance_run, provenance_sweep
from repro.app.report.multiverse import MULTIVERSE_RECORD, load_multiverse_record, multiverse_section
from repro.app.report.section_realism import realism_section
from repro.app.report.section_summary import summary_run
from repro.app.report.section_sweep import group_verdicts, summary_sweep, sweep_title
from repro.app.report.section_tables import tables_section_run, tables_section_sweep


__all__ = ["SECTION_TITLES", "build_report", "default_out_dir", "TIMESTAMP_PATTERNS"]

log = logging.getLogger("repro.app.report")


TIMESTAMP_PATTERNS = (r'<time class="built" datetime="[^"]*">[^<]*</time>', r"Built at [0-9T:\-+Z ]+ by")
"""Regular expressions of the only parts of a report that differ between two builds."""


_SNAPSHOT_MARK = ".repro-snapshot"


_GZIP_ABOVE = 64 * 1024  # snapshot CSVs larger than this are stored gzip-compressed


def _figures_section(run_figs, sweep_figs=(), rep_name: str | None = None) -> Section:
    s = Section("figures", SECTION_TITLES["figures"])
    for fig in sweep_figs:
        s.add(FigureBlock(fig))
    if rep_name and run_figs:
        s.add(Paragraph(f"The figures below are of the representative job {rep_name}."))
    for fig in run_figs:
        s.add(FigureBlock(fig))
    if not run_figs and not sweep_figs:
        s.add(Paragraph("No figure could be drawn: the run directory has no features.csv, model.json or silhouette_samples.csv."))
    return s


def _built_at() -> str:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (_dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc) if epoch
            else _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0))
    return when.strftime("%Y-%m-%dT%H:%M:%SZ")


def _document(data, out_dir: Path) -> tuple[str, Section | None, list[Section], list]:
    """The title, the first screen (:mod:`~repro.app.report.first_screen`; none for a robot noise
    sweep), the sections and the figures of a report."""
    from repro.app.report.figures import run_figures
    from repro.app.report.figures_sweep import sweep_figures

    if isinstance(data, RunData):
        run_figs, note_figs = run_figures(data)
        summary, claim_figs = summary_run(data)
        robot_figs = robot_figures(data)
        sections = [
            summary,
            tables_section_run(data),
            _figures_section(run_figs),
            robot_section(data, robot_figs),
            notes_section(data, note_figs),
            interpretations_section(data),
            provenance_run(data, out_dir),
        ]
        realism_figs = []
        if data.realism is not None:  # runs on data=realistic (data.realism_evidence)
            realism, realism_figs = realism_section(data)
            sections.insert(4, realism)
        title = f"Reproduction report: run {data.name}"
        first = first_screen(rows_from_claims(data.results["claims"]), lead=lead_text(data))
        return title, first, sections, claim_figs + run_figs + robot_figs + note_figs + realism_figs
    if isinstance(data, RobotSweepData):
        from repro.app.report.figures_robot import noise_curve_figure

        figs = [noise_curve_figure(data.curve)]
        return f"Robot noise ablation: sweep {data.name}", None, [noise_section(data, figs)], figs
    from repro.app.report.aggregate import group_jobs, varying_axes

    groups, source = group_jobs(data)
    rep = data.completed[0].run if data.completed else None
    axes = varying_axes(groups)
    sweep_figs = sweep_figures([g for g in groups if g.completed], axes) if data.completed else []
    run_figs, note_figs = run_figures(rep) if rep is not None else ([], [])
    notes = (notes_section(rep, note_figs, f"Notes of the representative job {rep.name}; the table after them "
                                            "gives their main numbers for every group.")
             if rep is not None else Section("notes", SECTION_TITLES["notes"]).add(Paragraph("No completed job.")))
    if rep is not None and len(data.completed) > 1:
        notes.subsections.append(Section("note-groups", "Reviewer notes across the sweep").add(sweep_notes_table(groups)))
    robot_figs = robot_figures(rep) if rep is not None else []
    robot = (robot_section(rep, robot_figs) if rep is not None
             else Section("robot", SECTION_TITLES["robot"]).add(Paragraph("No completed job.")))
    if rep is not None and rep.results.get("robot"):
        robot.blocks.insert(0, Paragraph(f"Of the representative job {rep.name}."))
    verdicts = [group_verdicts(g) for g in groups]
    lead = (f"{len(data.jobs)} job(s), {len(data.completed)} completed, in {len(groups)} group(s); each claim judged "
            "over its group's replicate seeds" + (f". {counts_text(verdicts[0])}" if len(groups) == 1 and verdicts[0] else "."))
    first = first_screen(rows_from_groups([g.label for g in groups], verdicts), lead=lead)
    sections = [
        summary_sweep(data, groups, source, verdicts),
        tables_section_sweep(data, groups, rep),
        _figures_section(run_figs, sweep_figs, rep.name if rep is not None else None),
        robot,
        notes,
        interpretations_section(rep),
        provenance_sweep(data, rep, out_dir),
    ]
    if axes:
        sections[2].blocks.insert(0, Paragraph("Ablation axes (overrides that differ between groups): " + ", ".join(axes) + "."))
    return sweep_title(data), first, sections, sweep_figs + run_figs + robot_figs + note_figs


def _block_kind(block) -> str:
    from repro.app.report import document as D

    for cls, name in ((D.Paragraph, "paragraph"), (D.Table, "table"), (D.FigureBlock, "figure"), (D.Code, "code")):
        if isinstance(block, cls):
            return name
    raise TypeError(f"unknown report block {type(block).__name__}")


def _image_size(data: bytes) -> tuple[int, int]:
    """Width and height of a PNG (from its IHDR chunk) or JPEG (lets the browser lay out before decoding)."""
    import struct

    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return struct.unpack(">II", data[16:24])
    from PIL import Image

    return Image.open(io.BytesIO(data)).size


def _env():
    from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

    env = Environment(
        loader=PackageLoader("repro.app.report", "templates"),
        autoescape=select_autoescape(enabled_extensions=("html", "html.j2"), default_for_string=True),
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    from repro.app.report import document as D

    env.filters.update(md_text=D.md_text, md_cell=D.md_cell, md_code=D.md_code, md_fence=D.md_fence)
    env.globals.update(b64=lambda data: base64.b64encode(data).decode("ascii"), block_kind=_block_kind,
                       image_size=_image_size)
    return env


def default_out_dir(path: str | Path) -> Path:
    """``outputs/reports/<name>`` next to the run: the ``outputs/`` beside the run roots
    (:func:`repro.paths.run_roots`) the run lies in, else the working directory's; ``<name>`` is
    the run's experiment name, else the directory's name. Never ``reports/`` (the committed
    samples) and never inside the run directory (the record)."""
    from repro import paths

    path = Path(path)
    name = None
    results = path / RESULTS_FILE
    if results.is_file():
        import json

        try:
            name = (json.loads(results.read_text()).get("config") or {}).get("experiment")
        except (OSError, ValueError):
            name = None
    resolved = path.resolve()
    base = Path()  # the working directory, named relatively as the user typed it
    for parent in resolved.parents:
        if parent.name in (paths.OUTPUTS_DIR, paths.MULTIRUN_DIR):
            base = parent.parent if parent.parent != Path.cwd().resolve() else Path()
            break
    return base / paths.OUTPUTS_DIR / paths.REPORTS_SUBDIR / (name or resolved.name)


def _snapshot(reader: Reader, source: Path, dest: Path) -> None:
    """Copy the files the report read into ``dest`` (large CSVs gzip-compressed, mtime 0)."""
    if dest.exists():
        if not (dest / _SNAPSHOT_MARK).is_file():
            raise ReportInputError(f"{dest} exists and is not a report snapshot; refusing to replace it")
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    import json

    marker = {"note": "files copied by `repro report --snapshot`; replaced on the next build", "name": source.resolve().name}
    _write(dest / _SNAPSHOT_MARK, (json.dumps(marker) + "\n").encode())
    root = source.resolve()
    for path in reader.read:
        rel = path.resolve().relative_to(root)
        target = dest / rel
        with io_operation("write the report's snapshot", target.parent):
            target.parent.mkdir(parents=True, exist_ok=True)
        data = path.read_bytes()
        if path.suffix == ".csv" and len(data) > _GZIP_ABOVE:
            _write(target.with_name(target.name + ".gz"), gzip.compress(data, compresslevel=9, mtime=0))
        else:
            _write(target, data)


def _write(path: Path, data: bytes) -> None:
    """One file of the report, atomically: a full disk leaves the old file or none, never half
    of one, and the error names the file."""
    with io_operation("write the report", path):
        write_bytes_atomic(data, path)


def build_report(path: str | Path, out: str | Path | None = None, *, snapshot: bool = False,
                 attach: bool = True, multiverse: str | Path | None = None) -> Path:
    """Build the report of a run or sweep directory.

    Parameters
    ----------
    path : path
        A run directory (holds results.json) or a multirun sweep directory.
    out : path, optional
        Output directory; default ``outputs/reports/<name>`` (see :func:`default_out_dir`).
    snapshot : bool
        Copy the files the report reads into ``<out>/run/`` and build from that copy, so the
        report directory is self-sufficient and can be rebuilt byte-for-byte.
    multiverse : path, optional
        A multiverse's sweep directory (or its ``multiverse.json``): its section goes first and the
        run's own sections are labelled one world. A sweep directory holding ``multiverse.json`` gets
        it without asking, and so does a snapshot (``snapshot`` copies the record to ``<out>/run/``).
    attach : bool
        Log ``index.html`` and ``report.md`` as artefacts (``report/``) of the MLflow run the
        run's ``job.json`` (a sweep's ``sweep.json``: its parent run) names; a store that cannot
        be reached is a warning, the report stands.

    Returns
    -------
    Path of ``index.html``.
    """
    path = Path(path)
    out_dir = Path(out) if out is not None else default_out_dir(path)
    data, reader = load(path)
    # a snapshot copy's run belongs to the directory it was copied from: attach to originals only
    mlflow_run = getattr(data, "mlflow", None) if attach and snapshot_name(path) is None else None  # robot sweeps: none
    if snapshot:
        if out_dir.resolve() == path.resolve() or path.resolve() in out_dir.resolve().parents:
            raise ReportInputError(f"--snapshot: the output {out_dir} must not be inside the run directory {path}")
        _snapshot(reader, path, out_dir / "run")
        data, reader = load(out_dir / "run")
    with io_operation("write the report", out_dir):
        out_dir.mkdir(parents=True, exist_ok=True)
    title, first, sections, figs = _document(data, out_dir)
    if multiverse is None and path.is_dir() and (path / MULTIVERSE_RECORD).is_file():
        multiverse = path  # a multiverse's sweep, or a snapshot that copied its record
    if multiverse is not None:
        record = load_multiverse_record(multiverse)
        if snapshot:  # the snapshot rebuilds the same report on its own
            _write(out_dir / "run" / MULTIVERSE_RECORD, json.dumps(record, indent=1, sort_keys=True).encode("utf-8"))
        mv_section, mv_figs = multiverse_section(record, one_world_below=isinstance(data, RunData))
        if first is not None:  # the first screen answers with the verdicts across worlds
            claims = data.results.get("claims", []) if isinstance(data, RunData) else []
            headings = {c["id"]: c.get("heading") for c in claims if c.get("heading")}
            counts = record["counts"]
            first = first_screen(rows_from_multiverse(record, headings),
                                 lead=(f"Verdicts across {counts['accepted']} accepted worlds of the multiverse "
                                       f"'{record.get('name')}' ({counts['run']} run, {counts['rejected']} rejected by "
                                       f"conditioning on Table III, {counts['screened_out']} screened out by realism); "
                                       "the one-world tables are below."))
        sections.insert(0, mv_section)
        figs = mv_figs + figs
    # index.html goes first and comes last: a build that fails half-way (a full disk) leaves no
    # index.html of the last build beside this build's figures
    for name in ("index.html", "report.md"):
        (out_dir / name).unlink(missing_ok=True)
    fig_dir = out_dir / "figures"
    if fig_dir.exists():
        for old in [*fig_dir.glob("*.png"), *fig_dir.glob("*.jpg")]:
            old.unlink()
    with io_operation("write the report", fig_dir):
        fig_dir.mkdir(exist_ok=True)
    for fig in figs:
        _write(fig_dir / fig.filename, fig.png)
    env = _env()
    context = {
        "title": title,
        "first_screen": first,
        "sections": sections,
        "built_at": _built_at(),
        "version": __version__,
        "kind": "run" if isinstance(data, RunData) else "sweep",
    }
    _write(out_dir / "report.md", env.get_template("report.md.j2").render(**context).encode("utf-8"))
    _write(out_dir / "index.html", env.get_template("report.html.j2").render(**context).encode("utf-8"))
    if mlflow_run is not None:
        from repro.app.tracking_commands import attach_report  # imports mlflow: only for a tracked run

        try:
            attach_report(mlflow_run, [out_dir / "index.html", out_dir / "report.md"])
        except ReproError as exc:  # the report itself is complete; say what was not attached
            log.warning("%s", exc)
    return out_dir / "index.html"
