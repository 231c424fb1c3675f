"""Help, ``repro describe`` and shell completion of the ``repro`` command, without Hydra.

Hydra's own ``--help`` composes the config and, to list each group's options, deep-copies its
config repository once per option (4-11 s here). This module answers the same questions from
the two places they are defined -- the option files ``conf/<group>/*.yaml`` and the schema
dataclasses of :mod:`repro.config` with their attribute docstrings -- without importing Hydra.
Rendering reads every schema's source for its attribute docstrings, so the rendered texts are
cached under ``.cache/cli-help/``, keyed by the sha256 of every source file and config file they
are derived from: an edit to either rebuilds them on the next call.

Shell completion: :mod:`repro.app.cli_completion`; the overrides of a command line checked
before Hydra and ``--cfg job``: :mod:`repro.app.cli_overrides`.
"""
from __future__ import annotations

import ast
import dataclasses
import functools
import hashlib
import inspect
import re
import sys
import textwrap
import typing
from enum import Enum
from pathlib import Path
from typing import Any, Iterator

import yaml

from repro import paths
from repro.store.atomic import write_text_atomic

__all__ = [
    "COMMAND_SCHEMAS",
    "FieldInfo",
    "schema_of",
    "group_options",
    "default_choices",
    "field_infos",
    "command_help",
    "describe",
    "cached",
    "print_help",
    "describe_main",
]

COMMAND_SCHEMAS: dict[str, tuple[str, str]] = {
    "generate": ("generate", "GenerateConfig"),
    "run": ("run", "RunConfig"),
    "render": ("render", "RenderCommandConfig"),
    "extract": ("extract", "ExtractConfig"),
    "robot": ("robot_cmd", "RobotCommandConfig"),
    "calibrate": ("calibrate", "CalibrateConfig"),
}
"""Command -> (primary config name in ``conf/``, schema dataclass name in :mod:`repro.config`)."""

CACHE_SUBDIR = "cli-help"
"""Directory under ``<project>/.cache/`` holding the rendered help texts."""

_NOT_GROUPS = ("hydra", "multiverse")  # conf/hydra/ configures Hydra itself; conf/multiverse/ `repro multiverse`


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """One leaf setting of a schema: dotted ``name``, ``type`` text, ``default``, the
    ``allowed`` values of an enum (empty otherwise) and its one-line ``doc``."""

    name: str
    type: str
    default: Any
    allowed: tuple[str, ...]
    doc: str


def schema_of(command: str) -> type:
    """The schema dataclass of a command (imports :mod:`repro.config`)."""
    # Imported here, not at module level: a cached text does not need it.
    from repro import config

    return getattr(config, COMMAND_SCHEMAS[command][1])


def _sources_digest(conf: Path) -> str:
    """sha256 over the package's sources and the config files (what the texts derive from)."""
    h = hashlib.sha256()
    package = paths.package_dir()
    for path in sorted(package.rglob("*.py")) + sorted(conf.rglob("*.yaml")):
        h.update(str(path).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def cached(conf: Path, key: str, build) -> str:
    """``build()``'s text, from ``.cache/cli-help/`` when the sources are unchanged."""
    digest = hashlib.sha256(f"{_sources_digest(conf)}|{key}".encode()).hexdigest()[:32]
    path = paths.project_root() / ".cache" / CACHE_SUBDIR / f"{digest}.txt"
    try:
        return path.read_text()
    except OSError:
        pass
    text = build()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(text, path)
    except OSError:  # a read-only checkout still gets its help, only uncached
        pass
    return text


# --------------------------------------------------------------------------- config files


def group_options(conf: Path) -> dict[str, list[str]]:
    """Options of every config group: ``{group: [option, ...]}`` from ``conf/<group>/*.yaml``."""
    out = {}
    for d in sorted(p for p in conf.iterdir() if p.is_dir() and p.name not in _NOT_GROUPS):
        out[d.name] = sorted(f.stem for f in d.glob("*.yaml"))
    return out


def default_choices(conf: Path, config_name: str) -> dict[str, str | None]:
    """``{group: default option}`` of a primary config's defaults list (``None``: optional, off)."""
    text = (conf / f"{config_name}.yaml").read_text()
    choices: dict[str, str | None] = {}
    for entry in (yaml.safe_load(text) or {}).get("defaults", []):
        if not isinstance(entry, dict):
            continue
        for key, value in entry.items():
            if key.startswith("override "):
                continue
            choices[key.replace("optional ", "").strip()] = value
    return choices


def option_summary(path: Path) -> str:
    """The first sentence of an option file's leading comment, on one line (``@package`` lines
    skipped; a sentence often goes on over several comment lines)."""
    words: list[str] = []
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line.startswith("#"):
            break
        text = line.lstrip("#").strip()
        if text.startswith("@package"):
            continue
        if not text:
            if words:
                break
            continue
        words.append(text)
    paragraph = " ".join(words)
    end = re.search(r"[.!?](?=\s+[A-Z(`])", paragraph)
    return paragraph[: end.end()] if end else paragraph


HELP_WIDTH = 100
"""Width ``--help`` and ``repro describe`` wrap their descriptions to (at word boundaries)."""


def wrap(prefix: str, text: str, *, indent: int | None = None, width: int = HELP_WIDTH) -> list[str]:
    """``prefix`` + ``text`` wrapped at word boundaries to ``width``; continuation lines indented
    by ``indent`` (default: the prefix's length). Never cuts a word."""
    if not text:
        return [prefix.rstrip()]
    pad = " " * (len(prefix) if indent is None else indent)
    return textwrap.wrap(text, width=width, initial_indent=prefix, subsequent_indent=pad,
                         break_long_words=False, break_on_hyphens=False) or [prefix.rstrip()]


# --------------------------------------------------------------------------- schemas


@functools.lru_cache(maxsize=None)
def _attribute_docs(cls: type) -> dict[str, str]:
    """``{field: docstring}`` of a dataclass: the string literal right after each annotated
    field (the convention of :mod:`repro.config`; Python keeps no record of it at run time)."""
    try:
        tree = ast.parse(inspect.getsource(cls))
    except (OSError, TypeError):
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs = {}
    for node, after in zip(body, body[1:]):
        if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def _first_sentence(text: str | None) -> str:
    """The summary of a docstring: its first paragraph on one line (wrapped where it is shown)."""
    return " ".join((text or "").strip().split("\n\n")[0].split())


def _class_doc(cls: type | None) -> str:
    doc = (cls.__doc__ or "") if cls else ""
    # a dataclass without a docstring gets its signature as __doc__: not a description
    return "" if cls is None or doc.startswith(f"{cls.__name__}(") else doc


def _type_text(tp: Any) -> tuple[str, tuple[str, ...]]:
    """A readable type and, for an enum, its allowed values."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin is typing.Union:
        inner = [a for a in args if a is not type(None)]
        text, allowed = _type_text(inner[0]) if len(inner) == 1 else (" | ".join(map(str, inner)), ())
        return f"{text} or null", allowed
    if origin in (list, tuple):
        inner = ", ".join(_type_text(a)[0] for a in args if a is not Ellipsis)
        return f"list[{inner}]", ()
    if origin is dict:
        return "dict", ()
    if isinstance(tp, type) and issubclass(tp, Enum):
        return "choice", tuple(str(m.value) for m in tp)
    return getattr(tp, "__name__", str(tp)), ()


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return "???"
    return value.value if isinstance(value, Enum) else value


def field_infos(cls: type, prefix: str = "") -> Iterator[FieldInfo]:
    """Every leaf setting of a schema dataclass, nested dataclasses as dotted names."""
    hints = typing.get_type_hints(cls)
    docs = _attribute_docs(cls)
    for f in dataclasses.fields(cls):
        tp = hints.get(f.name, f.type)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp):
            yield from field_infos(tp, prefix=f"{name}.")
            continue
        text, allowed = _type_text(tp)
        default = _default(f)
        if isinstance(default, list):
            default = [d.value if isinstance(d, Enum) else d for d in default]
        yield FieldInfo(name, text, default, allowed, _first_sentence(docs.get(f.name, "")))


def _group_schema(root: type, group: str) -> type | None:
    for f in dataclasses.fields(root):
        tp = typing.get_type_hints(root).get(f.name)
        if f.name == group and dataclasses.is_dataclass(tp):
            return tp
    return None


# --------------------------------------------------------------------------- output


def command_help(command: str, conf: Path, *, summary: str) -> str:
    """``repro COMMAND --help``: usage, each group with its description, options and default."""
    config_name = COMMAND_SCHEMAS[command][0]
    root = schema_of(command)
    defaults = default_choices(conf, config_name)
    options = group_options(conf)
    lines = [f"usage: repro {command} [GROUP=OPTION | KEY=VALUE ...] [-m] [--cfg job [--all-groups]]", "",
             *wrap("", summary), "", "Config groups (GROUP=OPTION; * = default; `repro describe GROUP` lists its keys):"]
    for group in defaults:
        if group not in options:
            continue
        sub = _group_schema(root, group)
        doc = _first_sentence(_class_doc(sub) or _attribute_docs(root).get(group, "")
                              or option_summary(conf / group / f"{defaults[group]}.yaml")
                              or f"(see `repro describe {group}`)")
        if group == "experiment":
            doc = "Presets that override several groups at once (conf/experiment/)."
        lines += wrap(f"  {group:<11} ", doc)
        for option in options[group]:
            mark = "*" if option == defaults[group] else " "
            lines += wrap(f"    {mark}{option:<28} ", option_summary(conf / group / f"{option}.yaml"))
    scalars = [i for i in field_infos(root) if "." not in i.name and i.name not in options]
    if scalars:
        lines += ["", "Top-level keys:"]
        for i in scalars:
            lines += wrap(f"  {f'{i.name}={i.default}':<14} ({i.type}) ", i.doc, indent=17)
    lines += [
        "",
        "Also: -m / --multirun (sweep over comma-separated values), hydra.run.dir=DIR (output directory),",
        "--cfg job (the composed config of the groups this run uses; add --all-groups for every group),",
        "-v (debug logs of every stage), -q / --quiet (only warnings, errors and the final line; progress",
        "lines otherwise, on a terminal or not), --hydra-help (Hydra's own flags).",
        "Shell completion: eval \"$(repro completion bash)\".",
    ]
    return "\n".join(lines) + "\n"


def describe(group: str, *, command: str = "run") -> str:
    """``repro describe GROUP``: every key of a group's schema with type, default, allowed values."""
    root = schema_of(command)
    sub = _group_schema(root, group)
    if sub is None:
        from repro.errors import ConfigError

        known = [f.name for f in dataclasses.fields(root) if _group_schema(root, f.name)]
        raise ConfigError(f"'{group}' is not a config group of repro {command}; expected one of {', '.join(known)}")
    lines = [f"{group}: {_first_sentence(_class_doc(sub))}", f"(schema {sub.__qualname__} in repro.config; "
             f"options: conf/{group}/*.yaml)", ""]
    for info in field_infos(sub, prefix=f"{group}."):
        allowed = f"  one of: {', '.join(info.allowed)}" if info.allowed else ""
        lines.append(f"  {info.name} : {info.type} = {info.default!r}{allowed}")
        if info.doc:
            lines += wrap("      ", info.doc)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- entry points of repro.app.cli


def _usage_summary(usage: str, command: str) -> str:
    """The command's description in ``repro --help``, with its continuation lines (indented deeper)."""
    lines = usage.splitlines()
    for n, line in enumerate(lines):
        if line.split()[:1] == [command] and line.startswith("  "):
            words = line.split()[1:]
            depth = len(line) - len(line.lstrip()) + 1
            for more in lines[n + 1:]:
                if not more.strip() or len(more) - len(more.lstrip()) <= depth:
                    break
                words += more.split()
            return " ".join(words)
    return ""


def print_help(command: str, conf: Path, *, usage: str) -> None:
    """``repro COMMAND --help``; ``usage`` is ``repro --help``'s text (its line on the command)."""
    summary = _usage_summary(usage, command)
    print(cached(conf, f"help|{command}", lambda: command_help(command, conf, summary=summary)), end="")


def describe_main(args: list[str], conf: Path) -> int:
    """``repro describe GROUP [--command CMD]``: a config group's schema, from its docstrings."""
    import argparse

    from repro.errors import ReproError

    parser = argparse.ArgumentParser(prog="repro describe", description="Fields of a config group: "
                                     "type, default, allowed values and what each one does.")
    parser.add_argument("group")
    parser.add_argument("--command", default="run", choices=list(COMMAND_SCHEMAS))
    ns = parser.parse_args(args)
    try:
        text = cached(conf, f"describe|{ns.command}|{ns.group}", lambda: describe(ns.group, command=ns.command))
    except ReproError as exc:
        print(f"repro describe: error: {exc}", file=sys.stderr)
        return 2
    print(text, end="")
    return 0
