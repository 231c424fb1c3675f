"""The ``repro`` commands that read what a run left behind, argparse-style (nothing to compose):
``repro report``, ``repro cache`` and ``repro log``. Each prints one ``repro <command>: error:``
line and returns 2 on bad input; :func:`repro.app.cli.main` dispatches to them."""
from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["report_main", "cache_command", "log_main"]


def report_main(argv: list[str]) -> int:
    """``repro report``: argparse-style (it reads a finished run; there is nothing to compose)."""
    import argparse
    import time

    parser = argparse.ArgumentParser(
        prog="repro report",
        description="Write a self-contained HTML report (index.html) and a Markdown report (report.md) "
        "of a run directory or a multirun sweep directory of `repro run`.",
    )
    parser.add_argument("path", metavar="RUN_OR_SWEEP_DIR", help="run directory (holds results.json) or sweep directory")
    parser.add_argument("--out", metavar="DIR", help="output directory (default: outputs/reports/<experiment or directory name>, in the outputs/ "
                        "beside the run's outputs/ or multirun/, else the working directory's)")
    parser.add_argument("--snapshot", action="store_true",
                        help="copy the files the report reads into DIR/run/ and build from the copy")
    parser.add_argument("--multiverse", metavar="SWEEP_DIR", help="a `repro multiverse` sweep directory (or its "
                        "multiverse.json): its section goes first, the run's own tables follow as one world")
    args = parser.parse_args(argv)
    from repro.app.report.kind import refusal

    problem = refusal(args.path)  # before the report's heavy imports: `repro report /tmp` is refused at once
    if problem:
        print(f"repro report: error: {problem}", file=sys.stderr)
        return 2
    from repro.errors import ReproError, StorageError
    from repro.app.report.build import build_report

    start = time.perf_counter()
    try:
        index = build_report(args.path, args.out, snapshot=args.snapshot, multiverse=args.multiverse)
    except ReproError as exc:
        print(f"repro report: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # --out unwritable, read-only, full, or a file in the way
        error = StorageError.from_os_error(exc, operation="write the report", path=args.out or "the report directory")
        print(f"repro report: error: {error}", file=sys.stderr)
        return 2
    size = sum(p.stat().st_size for p in index.parent.rglob("*") if p.is_file())
    print(f"repro report: wrote {index} and {index.with_name('report.md')} "
          f"({size / 1024:.0f} KiB in {index.parent}, {time.perf_counter() - start:.1f} s)", file=sys.stderr)
    print(index)
    return 0


def cache_command(args: list[str]) -> int:
    """``repro cache info|clear [STAGE]|prune --max-size SIZE [--dir DIR]``."""
    import argparse

    from repro.store.cache import STAGES, StageCache, parse_size

    parser = argparse.ArgumentParser(prog="repro cache", description="Inspect, clear or prune the stage cache.")
    parser.add_argument("action", choices=["info", "clear", "prune"])
    parser.add_argument("stage", nargs="?", choices=list(STAGES), help="only this stage (clear)")
    parser.add_argument("--dir", help="cache directory (default: $REPRO_CACHE_DIR or <project>/.cache/repro)")
    parser.add_argument("--max-size", metavar="SIZE", help="prune: remove least recently used entries "
                        "(last hit or store) until the cache holds at most SIZE (2G, 500M; K/M/G/T = 1000^n)")
    ns = parser.parse_args(args)
    cache = StageCache(ns.dir)
    from repro.errors import ReproError

    max_bytes = None
    if ns.action == "prune":
        try:
            max_bytes = parse_size(ns.max_size) if ns.max_size is not None else None
        except ValueError as exc:
            print(f"repro cache: error: --max-size: {exc}", file=sys.stderr)
            return 2
        if max_bytes is None:
            print("repro cache: error: prune needs --max-size SIZE (e.g. --max-size 2G)", file=sys.stderr)
            return 2
    try:
        cache.check_root(must_exist=ns.dir is not None)
    except ReproError as exc:
        print(f"repro cache: error: {exc}", file=sys.stderr)
        return 2
    if ns.action == "prune":
        done = cache.prune(max_bytes)
        print(f"removed {done['removed']} entr{'y' if done['removed'] == 1 else 'ies'} "
              f"({done['freed_bytes'] / 1e6:.1f} MB, least recently used first) from {cache.root}; "
              f"kept {done['kept']} ({done['kept_bytes'] / 1e6:.1f} MB)")
        return 0
    if ns.action == "clear":
        removed = cache.clear(ns.stage)
        stale = cache.clean_stale()
        print(f"removed {removed} entr{'y' if removed == 1 else 'ies'}"
              f"{f' and {stale} stale temporary dir(s)' if stale else ''} from {cache.root}")
        return 0
    info = cache.info()
    print(f"cache {info['root']}: {info['entries']} entries, {info['bytes'] / 1e6:.1f} MB")
    for stage, s in info["stages"].items():
        print(f"  {stage:<11} {s['entries']:>6} entries {s['bytes'] / 1e6:>9.1f} MB")
    if info["stale_temp"]:
        print(f"  {info['stale_temp']} temporary dir(s) of interrupted writers (`repro cache clear` removes them)")
    warning = cache.size_warning()
    if warning:
        print(warning)
    return 0


def _budget(text: str) -> float:
    import argparse
    import math

    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of seconds >= 0")
    return value


def log_main(argv: list[str]) -> int:
    """``repro log RUN_OR_SWEEP_DIR``: copy a finished directory to MLflow, or complete it."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="repro log",
        description="Log a finished run directory (or a sweep directory: its parent run and every job's run) "
        "to MLflow, or complete what an earlier attempt left unfinished. Idempotent: a run already in the store "
        "(found by its record id) is completed, never duplicated.")
    parser.add_argument("path", metavar="RUN_OR_SWEEP_DIR", help="run directory (holds job.json) or sweep directory "
                        "(holds sweep.json)")
    parser.add_argument("--uri", help="tracking URI (default: the one the run was configured with)")
    parser.add_argument("--budget", type=_budget, metavar="SECONDS",
                        help="retry budget in seconds (default: the run's tracking.retry_budget_s)")
    args = parser.parse_args(argv)
    from repro.errors import ReproError
    from repro.app.tracking import log_directory

    if not Path(args.path).is_dir():
        print(f"repro log: error: {args.path}: not a directory", file=sys.stderr)
        return 2
    try:
        done = log_directory(args.path, uri=args.uri, budget_s=args.budget)
    except ReproError as exc:
        print(f"repro log: error: {exc}", file=sys.stderr)
        return 2
    if done["status"] != "logged":  # the warning line said what failed
        print(f"repro log: {args.path} is not (completely) logged to {done['uri']}: {done['error']}", file=sys.stderr)
        return 1
    what = f"parent run {done['run_id']} with {done['children']} job run(s)" if "children" in done else \
        f"run {done['run_id']} ({done['run_name']})"
    print(f"repro log: {args.path} -> {done['uri']}: {what}", file=sys.stderr)
    return 0
