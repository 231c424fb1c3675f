"""Shell completion of ``repro`` (``eval "$(repro completion bash)"``).

bash's ``complete -C`` runs ``python -m repro.app.cli_completion`` with the command line in
``COMP_LINE``; it answers from the option files and the cached schema listing of
:mod:`repro.app.cli_help` (no Hydra), so a TAB costs about as much as ``repro run --help``.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from repro import paths
from repro.app.cli_help import COMMAND_SCHEMAS, cached, default_choices, field_infos, group_options, schema_of

__all__ = ["COMMANDS", "completion_script", "complete", "main"]

COMMANDS = [*COMMAND_SCHEMAS, "report", "diff", "ls", "show", "cache", "log", "multiverse", "describe", "completion", "help"]
"""Every command of ``repro`` (the dispatcher is :func:`repro.app.cli.main`)."""



def completion_script(shell: str = "bash") -> str:
    """A completion hook for ``repro`` (bash's ``complete -C``, zsh through bashcompinit)."""
    if shell not in ("bash", "zsh"):
        from repro.errors import ConfigError

        raise ConfigError(f"shell completion is available for bash and zsh, not '{shell}'")
    prefix = "autoload -U +X bashcompinit && bashcompinit\n" if shell == "zsh" else ""
    return f"{prefix}complete -o nospace -C '{sys.executable} -m repro.app.cli_completion' repro\n"


def _setting_values(command: str) -> str:
    """One line per leaf setting of a command: ``name<TAB>value,value`` (enum values, bools)."""
    lines = []
    for info in field_infos(schema_of(command)):
        values = info.allowed or (("true", "false") if info.type == "bool" else ())
        lines.append(f"{info.name}\t{','.join(values)}")
    return "\n".join(lines) + "\n"


def complete(line: str, conf: Path, commands: list[str]) -> list[str]:
    """Candidates for the last word of a ``repro ...`` command line (``COMP_LINE``)."""
    words = line.split()
    current = "" if line.endswith(" ") or not words else words.pop()
    if not words:  # nothing but the program name
        return [c for c in commands if c.startswith(current)]
    if len(words) == 1:
        return [c for c in commands if c.startswith(current)]
    command = words[1]
    options = group_options(conf)
    if command == "describe":
        return [g for g in options if g.startswith(current)]
    if command not in COMMAND_SCHEMAS:
        return []
    groups = [g for g in default_choices(conf, COMMAND_SCHEMAS[command][0]) if g in options]
    settings = dict(
        row.split("\t") for row in cached(conf, f"values|{command}", lambda: _setting_values(command)).splitlines()
    )
    if "=" in current:
        key, _, value = current.partition("=")
        values = options[key] if key in groups else [v for v in settings.get(key, "").split(",") if v]
        return [f"{key}={v}" for v in values if v.startswith(value)]
    keys = [f"{g}=" for g in groups] + [f"{name}=" for name in settings]
    return sorted({k for k in keys if k.startswith(current)})


def main(args: list[str]) -> int:
    """``repro completion bash|zsh``: print the completion hook to ``eval``."""
    from repro.errors import ReproError

    try:
        print(completion_script(args[0] if args else "bash"), end="")
    except ReproError as exc:
        print(f"repro completion: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _answer() -> int:  # bash's `complete -C` calls: PROG WORD PREVIOUS, the line in COMP_LINE
    line = os.environ.get("COMP_LINE", "")[: int(os.environ.get("COMP_POINT", "10000"))]
    for candidate in complete(line, paths.conf_dir(), COMMANDS):
        print(candidate)
    return 0


if __name__ == "__main__":  # pragma: no cover - exercised through a subprocess in tests
    sys.exit(_answer())
