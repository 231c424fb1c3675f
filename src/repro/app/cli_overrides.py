"""The overrides of a ``repro`` command line, before Hydra sees them.

:func:`check_override_keys` refuses a key the command's schema does not have in one line that
names the nearest valid key (``model.covarance_type`` -> "did you mean model.covariance_type?"),
before Hydra is imported: Hydra's own message for it comes seconds later and suggests adding
the key with ``+``, which is the wrong fix. ``--cfg job`` prints the composed config without
the sections the run never reads (:func:`print_used_config`).
"""
from __future__ import annotations

import sys
from pathlib import Path

from repro.app.cli_help import COMMAND_SCHEMAS, schema_of

__all__ = ["OVERWRITE_KEY", "INVOCATION_FLAGS", "HYDRA_ONLY_FLAGS", "override_keys", "check_override_keys",
           "wants_used_config", "print_used_config"]

OVERWRITE_KEY = "overwrite"
"""``repro run +overwrite=true``: move an earlier run's files aside instead of refusing the directory."""
INVOCATION_FLAGS = (OVERWRITE_KEY,)
"""Top-level keys a command line may add (``+key=value``) that are flags of this invocation, not
part of the schema (they are not recorded as the experiment's config)."""


def override_keys(args: list[str]) -> list[str]:
    """The config keys a command line sets, adds or deletes (``key=v``, ``+key=v``, ``++key=v``,
    ``~key``), without Hydra's own (``hydra.*``), group paths (``hydra/launcher=...``) and
    package overrides (``group@pkg=...``), which Hydra checks itself."""
    keys = []
    for arg in args:
        if arg.startswith("-") or not (arg.startswith("~") or "=" in arg):
            continue  # a flag (--cfg, -m) or a flag's value (job)
        key = arg.lstrip("+~").split("=", 1)[0]
        if key and not key.startswith("hydra") and "/" not in key and "@" not in key:
            keys.append(key)
    return keys


def check_override_keys(command: str, args: list[str]) -> None:
    """Refuse (:class:`~repro.errors.ConfigError`, one line) an override key ``command``'s schema
    does not have, naming the nearest valid one."""
    from repro.config.validation import check_keys

    check_keys(schema_of(command)(), override_keys(args), INVOCATION_FLAGS)


HYDRA_ONLY_FLAGS = ("-m", "--multirun", "--package", "-p", "--resolve", "--info", "-i", "--run", "-r",
                    "--config-path", "-cp", "--config-name", "-cn", "--config-dir", "-cd")
"""Flags after which ``--cfg job`` is left to Hydra's own printing."""


def wants_used_config(args: list[str]) -> bool:
    """``--cfg job`` among the arguments, and nothing only Hydra can honour."""
    return ("--cfg" in args and args[args.index("--cfg") + 1:][:1] == ["job"]
            and not set(args) & set(HYDRA_ONLY_FLAGS))


def print_used_config(command: str, args: list[str], conf: Path) -> int:
    """``--cfg job``: the composed config without the sections this run never reads."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from repro.app.extensions import EXTENSIONS
    from repro.config import register
    from repro.run.extensions import unused_sections

    i = args.index("--cfg")
    overrides = args[:i] + args[i + 2:]
    register()
    try:
        with initialize_config_dir(config_dir=str(conf), version_base="1.3", job_name=command):
            cfg = compose(COMMAND_SCHEMAS[command][0], overrides=overrides)
    except (HydraException, OmegaConfBaseException) as exc:  # Hydra's own message, no traceback
        cause = f" ({str(exc.__cause__).splitlines()[0]})" if exc.__cause__ else ""
        print(f"repro {command}: error: {str(exc).splitlines()[0]}{cause}", file=sys.stderr)
        return 2
    dropped = unused_sections(cfg, EXTENSIONS)
    plain = {k: v for k, v in OmegaConf.to_container(cfg, resolve=False).items() if k not in dropped}
    if dropped:
        print(f"# not used by this run (add --all-groups to show): {', '.join(dropped)}")
    print(OmegaConf.to_yaml(plain), end="")
    return 0
