"""The ``repro`` command: ``repro <command> [hydra overrides...]``.

Each Hydra command is a full Hydra app (``--cfg job``, ``--help``, ``-m``, ``hydra.run.dir=DIR``
behave as usual) whose task function only turns the composed config into dataclasses and calls
the library. User errors (:class:`repro.errors.ReproError`) end a single run with one clear
line on stderr and exit status 2; inside a multirun they are re-raised so the launcher records
the job as failed.
"""
from __future__ import annotations

import sys

try:  # a Ctrl-C while the command's own modules load is one line and exit 130 too (see main)
    import logging
    import os
    from pathlib import Path
    from typing import Callable

    from repro.app import hydra_mode
    from repro.app.cli_tasks import COMMANDS, conf_dir
except KeyboardInterrupt:
    print("repro: interrupted while starting", file=sys.stderr)
    raise SystemExit(130) from None

log = logging.getLogger("repro")

INTERRUPTED_EXIT = 130
"""Exit status of a command ended by Ctrl-C (SIGINT): 128 + 2, as a shell reports it."""
_interrupt: dict = {"what": "starting", "run_dir": None}
"""What a Ctrl-C would interrupt now (``what``) and the run directory of the task under way
(``run_dir``): :func:`main` names them in its one line."""

USAGE = """\
usage: repro <command> [overrides...]

Hydra commands (accept Hydra overrides, --cfg job, --help, -m; -v: debug logs;
                   -q: only warnings, errors and the final line):
  generate    write a synthetic landmark table + manifest.json to the run directory
  run         the paper's recognition experiment: features, GMM, voting, metrics, claims
  render      write synthetic RGB-D clips (colour video + depth + sidecar) of a generated dataset
  extract     clips (data.path=DIR) through video.backend=marker|mediapipe -> landmark table
  robot       each gesture's task with robosuite's Kinova3 over N seeds -> robot.json + table
  calibrate   tune the generator so the training silhouette matches Table III; writes the
              preset to its run directory (calibrate.install=true: into conf/data/)
  multiverse  repro multiverse name=NAME [multiverse.KEY=V] [run overrides]: every world of
              conf/multiverse/NAME.yaml as a job of `repro run -m`, then multiverse.json

Other commands:
  report      repro report RUN_OR_SWEEP_DIR [--out DIR] [--snapshot]: HTML + Markdown report
  diff        repro diff A B [--json]: config keys, metrics and verdicts that differ (runs or sweeps)
  ls          repro ls [--root DIR] [--uri URI] [--json] (alias show): runs, sweeps, verdicts
  cache       `repro cache info` / `clear [STAGE]` / `prune --max-size 2G`: the stage cache
  log         repro log RUN_OR_SWEEP_DIR [--uri URI]: log (or complete) a finished run or sweep in MLflow
  describe    repro describe GROUP [--command CMD]: a group's keys, types, defaults, allowed values
  completion  repro completion bash|zsh: shell completion (eval "$(repro completion bash)")
  help        show this message

Run `repro <command> --help` for the command's config groups and options.
"""


def _is_multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.get().mode == RunMode.MULTIRUN


def _guard(task: Callable, command: str):
    """Wrap a task so that user errors end a single run cleanly (see module docstring).

    Every config value is checked first (:func:`repro.app.config_check.check_composed`; a single
    run's config was already checked before Hydra wrote anything), before the task reads or
    writes anything. An :class:`OSError` the task did not name is reported as a
    :class:`~repro.errors.StorageError` (its path and errno) rather than as a traceback.
    """

    def wrapped(cfg):
        from hydra.core.hydra_config import HydraConfig

        from repro.app.config_check import check_composed
        from repro.errors import ReproError, StorageError

        hydra_dir = HydraConfig.get().runtime.output_dir if HydraConfig.initialized() else None
        _interrupt.update(what="running", run_dir=Path(hydra_dir) if hydra_dir else None)
        try:
            check_composed(cfg)
            outcome = task(cfg)
            _interrupt["what"] = "finishing"
            if hydra_dir and not _is_multirun():
                from repro.app.progress import is_quiet

                if is_quiet():  # the run's own last log line is hidden in quiet mode
                    print(f"repro {command}: done; results in {hydra_dir}", file=sys.stderr)
            return outcome
        except ReproError as exc:
            error = exc
        except OSError as exc:
            error = StorageError.from_os_error(exc, operation=f"read or write it during `repro {command}`")
        if _is_multirun():
            if command == "run":  # recorded as a failed job; the sweep goes on (repro.app.jobs)
                from repro.app.jobs import record_refused_job

                return record_refused_job(error)
            raise error
        _log_to_files(error)
        print(f"repro {command}: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None

    return wrapped


def _log_to_files(exc: BaseException) -> None:
    """Record the error in the run's log file (run.log) but not on the console: the console
    gets exactly one line, the ``repro <command>: error:`` one."""
    record = log.makeRecord(log.name, logging.ERROR, __file__, 0, "%s", (exc,), None)
    for logger in (log, logging.getLogger()):
        for handler in logger.handlers:
            if isinstance(handler, logging.FileHandler):
                handler.handle(record)


def _hydra_command(config_name: str, task: Callable, command: str) -> int:
    import hydra

    from repro.config import register

    register()
    hydra_mode.install(conf_dir())  # Hydra composes once, not twice (once only to read hydra.mode)
    app = hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name=config_name)(
        _guard(task, command)
    )
    _interrupt["what"] = "composing the config"
    if command != "run":
        app()
        return 0
    from repro.app import sweep

    try:
        app()
    except BaseException as exc:
        # Interrupted (Ctrl-C) or aborted (a launcher error) multirun: still write
        # summary.csv / aggregate.csv of the jobs that reported and end the parent run.
        outcome = sweep.finish_active(exc if not isinstance(exc, SystemExit) or exc.code else None)
        if isinstance(exc, KeyboardInterrupt) and outcome:
            print(f"repro {command}: interrupted; partial summary in {outcome['sweep_dir']}", file=sys.stderr)
            return INTERRUPTED_EXIT
        raise
    outcome = sweep.settle()
    if outcome is None:
        print(f"repro {command}: the sweep summary could not be written (see the log above)", file=sys.stderr)
        return 1
    if outcome.get("n_bad"):
        print(
            f"repro {command}: {outcome['n_bad']} of {outcome['n_jobs']} jobs did not succeed; see "
            f"{Path(outcome['sweep_dir']) / sweep.SUMMARY_FILE}",
            file=sys.stderr,
        )
        return 1
    return 0


def _interrupted_line(command: str | None) -> str:
    """The one line of a Ctrl-C: what it interrupted and, inside a task, its run directory's state.

    A ``job.json`` this process left ``running`` (the interrupt fell just before or after the
    job's own handler, :func:`repro.app.jobs.run_job`) is marked ``killed`` here, so a claimed run
    directory never looks running, or complete, after an interrupt."""
    prog = f"repro {command}" if command else "repro"
    line = f"{prog}: interrupted while {_interrupt['what']}"
    run_dir = _interrupt["run_dir"]
    if run_dir is None:
        return line
    try:
        from repro.app.job_record import now, read_json, write_json
        from repro.run.manifest import JOB_FILE

        record = read_json(run_dir / JOB_FILE)
        if not isinstance(record, dict):  # not claimed yet, or a command without a job record
            return f"{line} (in {run_dir})"
        if record.get("status") == "running" and record.get("pid") == os.getpid():
            record.update(status="killed", error="interrupted: Ctrl-C", finished=now())
            write_json(record, run_dir / JOB_FILE)
        return f"{line} ({run_dir / JOB_FILE}: {record.get('status')})"
    except Exception as exc:  # the interrupt is what the user must see
        return f"{line} ({run_dir}: its job record could not be read or marked: {exc})"


def main(argv: list[str] | None = None) -> int:
    """The ``repro`` command. A Ctrl-C (SIGINT) at any point -- start-up, composing, running --
    ends it with one line naming what was interrupted, and exit status 130."""
    _interrupt.update(what="starting", run_dir=None)
    args = list(sys.argv[1:] if argv is None else argv)
    command = args[0] if args and not args[0].startswith("-") else None
    try:
        return _main(args)
    except KeyboardInterrupt:
        return _report_interrupt(command)
    except Exception as exc:
        # Python wraps an interrupt raised inside some hooks (a class's __set_name__ while a module
        # is imported) in a RuntimeError whose cause is the KeyboardInterrupt
        if not _caused_by_interrupt(exc):
            raise
        return _report_interrupt(command)


def _caused_by_interrupt(exc: BaseException) -> bool:
    seen: set[int] = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        if isinstance(link, KeyboardInterrupt):
            return True
        seen.add(id(link))
        link = link.__cause__ or link.__context__
    return False


def _report_interrupt(command: str | None) -> int:
    try:
        print(_interrupted_line(command), file=sys.stderr)
    except KeyboardInterrupt:  # a second Ctrl-C while saying so
        pass
    return INTERRUPTED_EXIT


def _may_log_itself(overrides: list[str]) -> bool:
    """Whether a ``repro run`` with these arguments may log its own run to MLflow: not a sweep
    (its process logs the jobs), not with tracking switched off on the command line. Where the
    config switches it off, the run discards its logger process (:mod:`repro.app.tracking_child`)."""
    off = {"tracking=none", "tracking.enabled=false", "tracking.enabled=False"}
    return not any(a in ("-m", "--multirun") or a in off or a.startswith("hydra.mode=") for a in overrides)


def _main(args: list[str]) -> int:
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0
    command, rest = args[0], args[1:]
    if command in ("report", "cache"):
        _interrupt["what"] = "building the report" if command == "report" else "working on the stage cache"
    if command == "report":
        from repro.app.cli_tools import report_main

        return report_main(rest)
    if command == "cache":
        from repro.app.cli_tools import cache_command

        return cache_command(rest)
    if command == "diff":
        from repro.app.cli_diff import diff_main

        return diff_main(rest)
    if command in ("ls", "show"):
        from repro.app.cli_ls import ls_main

        return ls_main(rest, prog=f"repro {command}")
    if command == "log":
        from repro.app.cli_tools import log_main

        return log_main(rest)
    if command == "multiverse":
        from repro.app.multiverse import multiverse_main

        _interrupt["what"] = "running the multiverse"
        return multiverse_main(rest)
    if command == "describe":
        from repro.app.cli_help import describe_main

        return describe_main(rest, conf_dir())
    if command == "completion":
        from repro.app import cli_completion as completion

        return completion.main(rest)
    if command not in COMMANDS:
        print(f"repro: error: unknown command '{command}'\n\n{USAGE}", file=sys.stderr, end="")
        return 2
    from repro.errors import ReproError

    config_name, task = COMMANDS[command]
    from repro.app import cli_help  # help, describe and --cfg job without Hydra's slow listing

    if "--help" in rest or "-h" in rest:
        cli_help.print_help(command, conf_dir(), usage=USAGE)
        return 0
    if "-v" in rest or "--verbose" in rest:  # detail: the repro loggers at DEBUG (Hydra's own switch)
        rest = [a for a in rest if a not in ("-v", "--verbose")] + ["hydra.verbose=repro"]
    if "-q" in rest or "--quiet" in rest:  # only warnings, errors and the final line (repro.app.progress)
        from repro.app import progress

        os.environ[progress.QUIET_ENV] = "1"  # inherited by a launcher's workers and SLURM tasks
        rest = [a for a in rest if a not in ("-q", "--quiet")] + progress.quiet_overrides()
    from repro.app import cli_overrides

    try:
        cli_overrides.check_override_keys(command, rest)
    except ReproError as exc:
        print(f"repro {command}: error: {exc}", file=sys.stderr)
        return 2
    if "--all-groups" in rest:  # --cfg job of every group: Hydra's own printing
        rest = [a for a in rest if a != "--all-groups"]
    elif cli_overrides.wants_used_config(rest):
        return cli_overrides.print_used_config(command, rest, conf_dir())
    if command == "run" and _may_log_itself(rest):
        from repro.app import tracking_child

        tracking_child.start()  # mlflow imported on another core while Hydra composes and the run computes
    sys.argv = [f"repro-{command}", *rest]  # Hydra parses sys.argv
    try:
        return _hydra_command(config_name, task, command)
    except ReproError as exc:  # raised before Hydra took over (e.g. no conf/ directory)
        print(f"repro {command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
