"""A composed config checked before Hydra writes anything.

Hydra creates a single run's directory and writes ``.hydra/config.yaml`` before it calls the
task, so a value refused inside the task would leave a new directory behind -- or, in a used run
directory, replace the record of the run whose ``results.json`` is there. :class:`PreflightCallback`
(``hydra.callbacks.preflight`` in ``conf/hydra/default.yaml``) checks the composed config in
``on_run_start``, before both: a refusal is one ``repro <command>: error:`` line, exit status 2,
and nothing written. The task's guard checks again (:func:`check_composed`), which is what a
multirun job meets: its refusal is a failed job of the sweep (:func:`repro.app.jobs.record_refused_job`).
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path
from typing import Any, Iterable

from hydra.experimental.callback import Callback

from repro.app.cli_overrides import INVOCATION_FLAGS, OVERWRITE_KEY
from repro.errors import ConfigError, ReproError, io_operation

__all__ = ["OVERWRITE_KEY", "INVOCATION_FLAGS", "added_keys", "check_composed", "claim_explicit_run_dir", "PreflightCallback"]


def added_keys(overrides: Iterable[str]) -> list[str]:
    """The keys that Hydra overrides add past the schema (``+key=v``, ``++key=v``)."""
    return [o.lstrip("+").split("=", 1)[0] for o in overrides
            if o.startswith("+") and not o.lstrip("+").startswith("hydra.")]


def check_composed(cfg: Any, overrides: Iterable[str] | None = None) -> Any:
    """Turn a composed config (with or without Hydra's node) into its schema instance and
    check it (:func:`repro.config.validation.validate_config`); returns the instance. ``overrides``:
    the command line's (default: the running Hydra job's, or those in ``cfg.hydra``)."""
    from omegaconf import OmegaConf

    from repro.config.validation import validate_config

    if "hydra" in cfg and overrides is None:
        overrides = list(cfg.hydra.overrides.task)
    if overrides is None:
        from hydra.core.hydra_config import HydraConfig

        overrides = list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []
    flag = cfg.get(OVERWRITE_KEY, False) if OVERWRITE_KEY in cfg else False
    if not isinstance(flag, bool):
        raise ConfigError(f"+{OVERWRITE_KEY}={flag!r} is not allowed: expected true or false")
    # Field by field, as OmegaConf.to_object would convert the whole: Hydra's own node (present
    # before the run starts) holds values that resolve only later, and a copy without it would
    # take a deep copy of the whole tree.
    schema = OmegaConf.get_type(cfg)
    settings = schema(**{f.name: _plain(cfg[f.name]) for f in dataclasses.fields(schema) if f.name in cfg})
    validate_config(settings, added_keys=added_keys(overrides), extra_keys=INVOCATION_FLAGS)
    return settings


def _plain(value: Any) -> Any:
    from omegaconf import OmegaConf

    return OmegaConf.to_object(value) if OmegaConf.is_config(value) else value


def claim_explicit_run_dir(argv: list[str]) -> None:
    """Create an explicit ``hydra.run.dir=DIR`` (after the check), so that a file in the way, a
    read-only or full disk is one line naming DIR (Hydra itself would fail creating it with a
    traceback)."""
    if {"-m", "--multirun", "--help", "-h", "--hydra-help", "--cfg", "-c", "--info", "-i"} & set(argv):
        return  # a sweep's directories are Hydra's; the informational flags write nothing
    dirs = [a.split("=", 1)[1] for a in argv if a.startswith("hydra.run.dir=")]
    if dirs and "${" not in dirs[-1]:
        with io_operation("create the run directory", dirs[-1]):
            Path(dirs[-1]).mkdir(parents=True, exist_ok=True)


class PreflightCallback(Callback):
    """Check a single run's config before Hydra creates its directory (see the module docstring)."""

    def on_run_start(self, config: Any, **kwargs: Any) -> None:
        command = str(config.hydra.job.name)
        try:
            check_composed(config)
            claim_explicit_run_dir(sys.argv[1:])
        except ReproError as exc:
            print(f"repro {command}: error: {exc}", file=sys.stderr)
            raise SystemExit(2) from None
