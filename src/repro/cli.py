"""The ``repro`` command: ``repro <command> [hydra overrides...]``.

Each Hydra command is a full Hydra app (``--cfg job``, ``--help``, ``-m``, ``hydra.run.dir=DIR``
behave as usual) whose task function only turns the composed config into dataclasses and calls
the library. User errors (:class:`repro.errors.ReproError`) end a single run with one clear
line on stderr and exit status 2; inside a multirun they are re-raised so the launcher records
the job as failed.
"""
from __future__ import annotations

import logging
import os
import sys
from pathlib import Path
from typing import Callable

log = logging.getLogger("repro")

USAGE = """\
usage: repro <command> [overrides...]

Hydra commands (accept Hydra overrides, --cfg job, --help, -m):
  generate    write a synthetic landmark table + manifest.json to the run directory
  run         the paper's recognition experiment: features, GMM, voting, metrics, claims
  robot       each gesture's task with robosuite's Kinova3 over N seeds -> robot.json + table

Other commands:
  help        show this message

Run `repro <command> --help` for the command's config groups and options.
"""


def conf_dir() -> Path:
    """The ``conf/`` directory of the project (``REPRO_CONF_DIR`` overrides)."""
    env = os.environ.get("REPRO_CONF_DIR")
    path = Path(env) if env else Path(__file__).resolve().parents[2] / "conf"
    if not (path / "run.yaml").is_file():
        from repro.errors import ConfigError

        raise ConfigError(
            f"config directory {path} not found (expected run.yaml in it); install repro "
            "editable from its checkout (`make venv`) or set REPRO_CONF_DIR"
        )
    return path


def _output_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def _is_multirun() -> bool:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    return HydraConfig.get().mode == RunMode.MULTIRUN


def _guard(task: Callable, command: str):
    """Wrap a task so that user errors end a single run cleanly (see module docstring)."""

    def wrapped(cfg):
        from repro.errors import ReproError

        try:
            return task(cfg)
        except ReproError as exc:
            if _is_multirun():
                raise
            log.error("%s", exc)
            print(f"repro {command}: error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None

    return wrapped


def _hydra_command(config_name: str, task: Callable, command: str) -> int:
    import hydra

    from repro.config import register

    register()
    app = hydra.main(version_base="1.3", config_path=str(conf_dir()), config_name=config_name)(
        _guard(task, command)
    )
    app()
    return 0


# --------------------------------------------------------------------------- tasks


def _to_object(cfg, schema):
    from omegaconf import OmegaConf

    obj = OmegaConf.to_object(cfg)
    assert isinstance(obj, schema), type(obj)
    return obj


def generate_task(cfg) -> None:
    from repro.config import GenerateConfig
    from repro.datasets import write_generated

    settings = _to_object(cfg, GenerateConfig)
    out = _output_dir()
    manifest = write_generated(settings, out)
    log.info("wrote %s (%d videos) and manifest.json to %s", manifest["table"], manifest["n_videos"], out)


def run_task(cfg):
    from repro.config import RunConfig
    from repro.pipeline import run_pipeline

    settings = _to_object(cfg, RunConfig)
    results = run_pipeline(settings, _output_dir())
    return results["metrics"]


def robot_task(cfg):
    from repro.config import RobotCommandConfig
    from repro.datasets import write_json_atomic

    settings = _to_object(cfg, RobotCommandConfig)
    # Imports robosuite: a missing or broken install is an OptionalDependencyError (one line).
    from repro.robot.validation import format_table, run_benchmark

    out = _output_dir()
    result = run_benchmark(settings.robot, seed=settings.seed)
    out.mkdir(parents=True, exist_ok=True)
    if settings.robot.frames:
        from repro.robot.frames import record_frames

        result["frames"] = record_frames(settings.robot, seed=settings.seed, out_dir=out / "frames")
        log.info("wrote %d frames to %s", 2 * len(result["frames"]), out / "frames")
    write_json_atomic(result, out / "robot.json")  # last: a robot.json means a complete run
    print(format_table(result))
    log.info("wrote robot.json to %s", out)
    return result["metrics"]


COMMANDS: dict[str, tuple[str, Callable]] = {
    "generate": ("generate", generate_task),
    "run": ("run", run_task),
    "robot": ("robot_cmd", robot_task),
}


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE, end="")
        return 0
    command, rest = args[0], args[1:]
    if command not in COMMANDS:
        print(f"repro: error: unknown command '{command}'\n\n{USAGE}", file=sys.stderr, end="")
        return 2
    from repro.errors import ReproError

    config_name, task = COMMANDS[command]
    sys.argv = [f"repro-{command}", *rest]  # Hydra parses sys.argv
    try:
        return _hydra_command(config_name, task, command)
    except ReproError as exc:  # raised before Hydra took over (e.g. no conf/ directory)
        print(f"repro {command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
